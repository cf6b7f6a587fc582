#include "vtk_envelope_view.h"

#include <pcl_grasp_envelope/visualization/viewer_poly_data.h>

#include <pcl/visualization/pcl_visualizer.h>

#include <filesystem>
#include <map>
#include <vtkActor.h>
#include <vtkLogger.h>
#include <vtkPNGWriter.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkRendererCollection.h>
#include <vtkWindowToImageFilter.h>

#include "x11_display.h"

namespace vg = pcl::grasp_envelope::viewer_geometry;

namespace
{

vtkSmartPointer<vtkActor>
makeActor (const vg::Layer& layer)
{
  auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New ();
  mapper->SetInputData (vg::makePolyData (layer.geometry));
  mapper->ScalarVisibilityOn ();
  mapper->SetColorModeToDirectScalars ();
  auto actor = vtkSmartPointer<vtkActor>::New ();
  actor->SetMapper (mapper);
  const vg::Appearance& a = layer.appearance;
  vtkProperty* p = actor->GetProperty ();
  if (a.representation == vg::Appearance::Representation::WIREFRAME)
    p->SetRepresentationToWireframe ();
  if (!a.lighting)
    p->LightingOff ();
  p->SetOpacity (a.opacity);
  p->SetLineWidth (a.line_width);
  p->SetPointSize (a.point_size);
  p->SetAmbient (a.ambient);
  p->SetDiffuse (a.diffuse);
  return actor;
}

} // namespace

struct pcl::grasp_envelope::detail::VtkEnvelopeView::Impl
{
  std::shared_ptr<X11Display> display;
  pcl::visualization::PCLVisualizer::Ptr viewer;
  bool offscreen = false;
  std::map<std::string, vtkSmartPointer<vtkActor>> actors;

  ~Impl ()
  {
    actors.clear ();
    viewer.reset (); // the window lets go of the display before the display may close
  }

  vtkRenderer* renderer () const { return viewer->getRendererCollection ()->GetFirstRenderer (); }
};

pcl::grasp_envelope::detail::VtkEnvelopeView::VtkEnvelopeView () : impl_ (new Impl) {}

pcl::grasp_envelope::detail::VtkEnvelopeView::~VtkEnvelopeView () = default;

bool
pcl::grasp_envelope::detail::VtkEnvelopeView::isOpen () const
{
  return impl_->viewer != nullptr;
}

bool
pcl::grasp_envelope::detail::VtkEnvelopeView::isOffscreen () const
{
  return impl_->offscreen;
}

void
pcl::grasp_envelope::detail::VtkEnvelopeView::open (const std::shared_ptr<X11Display>& display,
                                                    bool offscreen, int width, int height,
                                                    const KeyCallback& on_key)
{
  // VTK 9 warns about deprecated shader accessors on every first render; keep errors only.
  vtkLogger::SetStderrVerbosity (vtkLogger::VERBOSITY_ERROR);
  Impl& impl = *impl_;
  impl.actors.clear ();
  impl.viewer.reset ();
  impl.display = display;
  // The window is given our connection before PCLVisualizer asks it for the screen size, so
  // VTK never opens (and never aborts on) a connection of its own.
  auto renderer = vtkSmartPointer<vtkRenderer>::New ();
  auto window = vtkSmartPointer<vtkRenderWindow>::New ();
  impl.display->attachTo (*window);
  impl.viewer.reset (
    new pcl::visualization::PCLVisualizer (renderer, window, "pcl_grasp_envelope", !offscreen));
  impl.offscreen = offscreen;
  if (offscreen)
    window->SetOffScreenRendering (1);
  window->SetSize (width, height);
  impl.viewer->setBackgroundColor (1.0, 1.0, 1.0);
  if (!offscreen && on_key)
    impl.viewer->registerKeyboardCallback (
      [on_key] (const pcl::visualization::KeyboardEvent& event)
      {
        if (event.keyDown ())
          on_key (event.getKeySym ());
      });
}

void
pcl::grasp_envelope::detail::VtkEnvelopeView::setLayer (const viewer_geometry::Layer& layer)
{
  removeLayer (layer.name);
  if (vg::isEmpty (layer.geometry))
    return;
  auto actor = makeActor (layer);
  impl_->renderer ()->AddActor (actor);
  impl_->actors[layer.name] = actor;
}

void
pcl::grasp_envelope::detail::VtkEnvelopeView::removeLayer (const std::string& name)
{
  auto it = impl_->actors.find (name);
  if (it == impl_->actors.end ())
    return;
  impl_->renderer ()->RemoveActor (it->second);
  impl_->actors.erase (it);
}

void
pcl::grasp_envelope::detail::VtkEnvelopeView::setCaption (const std::string& text)
{
  if (!impl_->viewer->updateText (text, 10, 30, 14, 0.1, 0.1, 0.1, "caption"))
    impl_->viewer->addText (text, 10, 30, 14, 0.1, 0.1, 0.1, "caption");
}

void
pcl::grasp_envelope::detail::VtkEnvelopeView::setCamera (const viewer_geometry::CameraView& camera)
{
  vtkRenderer* renderer = impl_->renderer ();
  if (camera.frame_all)
  {
    renderer->ResetCamera ();
    return;
  }
  impl_->viewer->setCameraPosition (camera.eye.x (), camera.eye.y (), camera.eye.z (), camera.center.x (),
                                    camera.center.y (), camera.center.z (), camera.up.x (), camera.up.y (),
                                    camera.up.z ());
  renderer->ResetCameraClippingRange ();
}

void
pcl::grasp_envelope::detail::VtkEnvelopeView::setSize (int width, int height)
{
  impl_->viewer->getRenderWindow ()->SetSize (width, height);
}

void
pcl::grasp_envelope::detail::VtkEnvelopeView::render ()
{
  impl_->viewer->getRenderWindow ()->Render ();
}

bool
pcl::grasp_envelope::detail::VtkEnvelopeView::writePng (const std::string& path)
{
  vtkRenderWindow* window = impl_->viewer->getRenderWindow ();
  window->Render ();
  auto grab = vtkSmartPointer<vtkWindowToImageFilter>::New ();
  grab->SetInput (window);
  grab->SetInputBufferTypeToRGB ();
  grab->ReadFrontBufferOff ();
  grab->Update ();
  auto writer = vtkSmartPointer<vtkPNGWriter>::New ();
  writer->SetFileName (path.c_str ());
  writer->SetInputConnection (grab->GetOutputPort ());
  writer->Write ();
  std::error_code ec;
  return writer->GetErrorCode () == 0 && std::filesystem::exists (path, ec);
}

void
pcl::grasp_envelope::detail::VtkEnvelopeView::spin ()
{
  impl_->viewer->spin ();
}
