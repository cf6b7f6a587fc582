#include <pcl_grasp_envelope/common/pose_utils.h>
#include <pcl_grasp_envelope/visualization/grasp_envelope_visualizer.h>
#include <pcl_grasp_envelope/visualization/viewer_geometry.h>

#include <pcl/console/print.h>
#include <pcl/visualization/pcl_visualizer.h>

#include <X11/Xlib.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <sstream>
#include <thread>
#include <vtkActor.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkLogger.h>
#include <vtkPNGWriter.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkRendererCollection.h>
#include <vtkUnsignedCharArray.h>
#include <vtkWindowToImageFilter.h>

namespace
{

using pcl::grasp_envelope::viewer_geometry::Rgb;

const Rgb kPalmColor = {70, 80, 100};
const Rgb kFingerColor = {235, 140, 20};
const Rgb kMemberPalmColor = {120, 130, 150};
const Rgb kMemberFingerColor = {240, 180, 90};
const Rgb kPrimitiveColor = {20, 150, 60};
const Rgb kAxisColor = {10, 90, 30};
const Rgb kFootprintPalmColor = {215, 40, 40};

/// Lines (polyline segments) with one color per segment.
struct LineBuilder
{
  vtkSmartPointer<vtkPoints> points = vtkSmartPointer<vtkPoints>::New ();
  vtkSmartPointer<vtkCellArray> lines = vtkSmartPointer<vtkCellArray>::New ();
  vtkSmartPointer<vtkUnsignedCharArray> colors = vtkSmartPointer<vtkUnsignedCharArray>::New ();

  LineBuilder ()
  {
    colors->SetNumberOfComponents (3);
    colors->SetName ("Colors");
  }

  void polyline (const std::vector<Eigen::Vector3f>& pts, const Rgb& color)
  {
    if (pts.size () < 2)
      return;
    std::vector<vtkIdType> ids;
    for (const auto& p : pts)
      ids.push_back (points->InsertNextPoint (p.x (), p.y (), p.z ()));
    lines->InsertNextCell (static_cast<vtkIdType> (ids.size ()), ids.data ());
    colors->InsertNextTypedTuple (color.data ());
  }

  vtkSmartPointer<vtkPolyData> polyData () const
  {
    auto poly = vtkSmartPointer<vtkPolyData>::New ();
    poly->SetPoints (points);
    poly->SetLines (lines);
    poly->GetCellData ()->SetScalars (colors);
    return poly;
  }
};

/// Samples of an angular range of an axis: the whole circle on a wrap axis, else [min, max].
std::vector<float>
angleSamples (const pcl::GraspEnvelopeAxis& axis, int segments)
{
  std::vector<float> a;
  const float lo = axis.min;
  const float hi = axis.wrap ? axis.min + static_cast<float> (2.0 * M_PI) : axis.max;
  for (int s = 0; s <= segments; ++s)
    a.push_back (lo + (hi - lo) * static_cast<float> (s) / static_cast<float> (segments));
  return a;
}

vtkSmartPointer<vtkActor>
makeActor (const vtkSmartPointer<vtkPolyData>& poly)
{
  auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New ();
  mapper->SetInputData (poly);
  mapper->ScalarVisibilityOn ();
  mapper->SetColorModeToDirectScalars ();
  auto actor = vtkSmartPointer<vtkActor>::New ();
  actor->SetMapper (mapper);
  return actor;
}

Rgb
fingerFootprintColor (float opening_lo, float q_open)
{
  // Dark blue where the fingers reach the cell when nearly closed, light where only wide open.
  const float t = q_open > 0.f ? std::min (std::max (opening_lo / q_open, 0.f), 1.f) : 0.f;
  return {static_cast<std::uint8_t> (30 + 140 * t), static_cast<std::uint8_t> (80 + 140 * t),
          static_cast<std::uint8_t> (200 + 50 * t)};
}

std::string
formatIndex (const pcl::GraspEnvelopePrimitive::Index& index)
{
  std::ostringstream s;
  s << "(" << index[0] << ", " << index[1] << ", " << index[2] << ")";
  return s.str ();
}

} // namespace

namespace
{

/** \brief XOpenDisplay with retries. Xvfb on some virtual machines drops a few percent of new
 * connections during the connection setup; VTK aborts the process when its own
 * XOpenDisplay fails, so the visualizer opens the connection itself and hands it to VTK. */
Display*
openDisplayWithRetry ()
{
  for (int attempt = 0; attempt < 50; ++attempt)
  {
    if (Display* display = XOpenDisplay (nullptr))
      return display;
    std::this_thread::sleep_for (std::chrono::milliseconds (20));
  }
  return nullptr;
}

} // namespace

struct pcl::GraspEnvelopeVisualizer::Impl
{
  /** \brief The X connection the render window uses (owned here, not by VTK). */
  Display* display = nullptr;
  pcl::visualization::PCLVisualizer::Ptr viewer;
  bool offscreen = false;
  bool static_drawn = false;
  bool camera_placed = false;
  std::map<std::string, vtkSmartPointer<vtkActor>> actors;

  ~Impl ()
  {
    actors.clear ();
    viewer.reset (); // the window lets go of the display before it is closed
    if (display)
      XCloseDisplay (display);
  }

  vtkRenderer* renderer () const { return viewer->getRendererCollection ()->GetFirstRenderer (); }

  void setActor (const std::string& name, const vtkSmartPointer<vtkActor>& actor)
  {
    removeActor (name);
    if (!actor)
      return;
    renderer ()->AddActor (actor);
    actors[name] = actor;
  }

  void removeActor (const std::string& name)
  {
    auto it = actors.find (name);
    if (it == actors.end ())
      return;
    renderer ()->RemoveActor (it->second);
    actors.erase (it);
  }
};

pcl::GraspEnvelopeVisualizer::GraspEnvelopeVisualizer () : impl_ (new Impl) {}

pcl::GraspEnvelopeVisualizer::~GraspEnvelopeVisualizer () = default;

// ------------------------------------------------------------------------ inputs

void
pcl::GraspEnvelopeVisualizer::setSceneMesh (const pcl::PolygonMesh::ConstPtr& mesh)
{
  mesh_ = mesh;
  impl_->static_drawn = false;
}

void
pcl::GraspEnvelopeVisualizer::setCloud (const pcl::PCLPointCloud2::ConstPtr& cloud)
{
  cloud_ = cloud;
  impl_->static_drawn = false;
}

void
pcl::GraspEnvelopeVisualizer::setPrimitive (const GraspEnvelopePrimitive& primitive)
{
  primitive_ = primitive;
  has_primitive_ = true;
  impl_->static_drawn = false;
  impl_->camera_placed = false;
}

void
pcl::GraspEnvelopeVisualizer::setGripper (const GripperModel& gripper)
{
  gripper_ = gripper;
}

void
pcl::GraspEnvelopeVisualizer::setImageSize (int width, int height)
{
  width_ = std::max (16, width);
  height_ = std::max (16, height);
}

bool
pcl::GraspEnvelopeVisualizer::setEnvelopes (const std::vector<GraspEnvelope>& envelopes)
{
  for (std::size_t e = 0; e < envelopes.size (); ++e)
    for (std::size_t m = 0; m < envelopes[e].samples.size (); ++m)
    {
      std::string why;
      if (!isRigidTransform (envelopes[e].samples[m].pose, 1e-3f, &why))
      {
        PCL_ERROR ("[pcl::GraspEnvelopeVisualizer::setEnvelopes] envelope %zu (rank %d), member "
                   "%zu %s: the pose is not rigid (%s)\n",
                   e, envelopes[e].rank, m, formatIndex (envelopes[e].samples[m].index).c_str (),
                   why.c_str ());
        return false;
      }
    }
  envelopes_ = envelopes;
  if (!envelopes_.empty ())
  {
    primitive_ = envelopes_.front ().primitive;
    has_primitive_ = true;
    impl_->static_drawn = false;
  }
  current_envelope_ = 0;
  current_sample_ = envelopes_.empty () ? 0 : centreMember (envelopes_.front ());
  impl_->camera_placed = false;
  return true;
}

bool
pcl::GraspEnvelopeVisualizer::setEnvelopeSet (const GraspEnvelopeSet& set)
{
  std::vector<GraspEnvelope> envelopes = set.envelopes;
  if (!setEnvelopes (envelopes))
    return false;
  setPrimitive (set.primitive);
  setGripper (set.gripper);
  if (set.map_resolution > 0.f)
    setMapResolution (set.map_resolution);
  return true;
}

bool
pcl::GraspEnvelopeVisualizer::loadEnvelopeFile (const std::string& path, std::string* why)
{
  GraspEnvelopeSet set;
  if (!set.load (path))
  {
    if (why)
      *why = set.getLastError ();
    return false;
  }
  if (!setEnvelopeSet (set))
  {
    if (why)
      *why = "an envelope member has a non-rigid pose";
    return false;
  }
  return true;
}

// --------------------------------------------------------------------- selection

std::size_t
pcl::GraspEnvelopeVisualizer::centreMember (const GraspEnvelope& envelope) const
{
  // The member nearest to the members' mean position: a representative posture in the middle
  // of the envelope, whatever order the members are listed in.
  if (envelope.samples.empty ())
    return 0;
  Eigen::Vector3f mean = Eigen::Vector3f::Zero ();
  for (const auto& m : envelope.samples)
    mean += m.pose.translation ();
  mean /= static_cast<float> (envelope.samples.size ());
  std::size_t best = 0;
  float best_distance = std::numeric_limits<float>::infinity ();
  for (std::size_t i = 0; i < envelope.samples.size (); ++i)
  {
    const float d = (envelope.samples[i].pose.translation () - mean).squaredNorm ();
    if (d < best_distance)
    {
      best_distance = d;
      best = i;
    }
  }
  return best;
}

bool
pcl::GraspEnvelopeVisualizer::setCurrentEnvelope (std::size_t position)
{
  if (position >= envelopes_.size ())
  {
    PCL_ERROR ("[pcl::GraspEnvelopeVisualizer::setCurrentEnvelope] there is no envelope at "
               "position %zu (%zu envelopes)\n",
               position, envelopes_.size ());
    return false;
  }
  current_envelope_ = position;
  current_sample_ = centreMember (envelopes_[position]);
  return true;
}

bool
pcl::GraspEnvelopeVisualizer::setCurrentEnvelopeByRank (int rank)
{
  for (std::size_t e = 0; e < envelopes_.size (); ++e)
    if (envelopes_[e].rank == rank)
      return setCurrentEnvelope (e);
  PCL_ERROR ("[pcl::GraspEnvelopeVisualizer::setCurrentEnvelopeByRank] there is no envelope of "
             "rank %d (%zu envelopes)\n",
             rank, envelopes_.size ());
  return false;
}

bool
pcl::GraspEnvelopeVisualizer::setSample (const Index& index)
{
  if (envelopes_.empty ())
  {
    PCL_ERROR ("[pcl::GraspEnvelopeVisualizer::setSample] no envelopes are set\n");
    return false;
  }
  const auto& members = envelopes_[current_envelope_].samples;
  for (std::size_t i = 0; i < members.size (); ++i)
    if (members[i].index == index)
    {
      current_sample_ = i;
      return true;
    }
  PCL_ERROR ("[pcl::GraspEnvelopeVisualizer::setSample] sample %s is not a member of the "
             "envelope of rank %d (%zu members)\n",
             formatIndex (index).c_str (), envelopes_[current_envelope_].rank, members.size ());
  return false;
}

void
pcl::GraspEnvelopeVisualizer::stepEnvelope (int step)
{
  if (envelopes_.empty ())
    return;
  const long n = static_cast<long> (envelopes_.size ());
  const long next = ((static_cast<long> (current_envelope_) + step) % n + n) % n;
  setCurrentEnvelope (static_cast<std::size_t> (next));
}

void
pcl::GraspEnvelopeVisualizer::stepSample (int step)
{
  if (envelopes_.empty () || envelopes_[current_envelope_].samples.empty ())
    return;
  const long n = static_cast<long> (envelopes_[current_envelope_].samples.size ());
  current_sample_ = static_cast<std::size_t> (((static_cast<long> (current_sample_) + step) % n + n) % n);
}

// ---------------------------------------------------------------------- geometry

std::vector<std::size_t>
pcl::GraspEnvelopeVisualizer::drawnMemberPositions () const
{
  std::vector<std::size_t> positions;
  if (envelopes_.empty ())
    return positions;
  const std::size_t n = envelopes_[current_envelope_].samples.size ();
  if (n <= max_glyphs_)
  {
    for (std::size_t i = 0; i < n; ++i)
      positions.push_back (i);
    return positions;
  }
  for (std::size_t g = 0; g < max_glyphs_; ++g)
    positions.push_back (max_glyphs_ > 1 ? g * (n - 1) / (max_glyphs_ - 1) : 0);
  if (std::find (positions.begin (), positions.end (), current_sample_) == positions.end ())
    positions.push_back (current_sample_);
  return positions;
}

std::vector<pcl::GripperGlyph>
pcl::GraspEnvelopeVisualizer::getMemberGlyphs () const
{
  std::vector<GripperGlyph> glyphs;
  for (const std::size_t i : drawnMemberPositions ())
  {
    const GraspEnvelopeMember& m = envelopes_[current_envelope_].samples[i];
    glyphs.push_back (makeGripperGlyph (gripper_, m.pose, glyphOpening (gripper_, m.q_min, m.q_max)));
  }
  return glyphs;
}

bool
pcl::GraspEnvelopeVisualizer::getSampleGlyph (GripperGlyph& glyph) const
{
  if (envelopes_.empty () || envelopes_[current_envelope_].samples.empty ())
    return false;
  const GraspEnvelopeMember& m = envelopes_[current_envelope_].samples[current_sample_];
  glyph = makeGripperGlyph (gripper_, m.pose, glyphOpening (gripper_, m.q_min, m.q_max));
  return true;
}

std::vector<pcl::FootprintCell>
pcl::GraspEnvelopeVisualizer::getSampleFootprint () const
{
  if (envelopes_.empty () || envelopes_[current_envelope_].samples.empty ())
    return {};
  const GraspEnvelopeMember& m = envelopes_[current_envelope_].samples[current_sample_];
  // The collision map's grid lives in the primitive frame (Sec. III-B); without a primitive
  // the map frame stands in for it.
  const Eigen::Isometry3f primitive_in_map
    = has_primitive_ ? primitive_.getPose () : Eigen::Isometry3f::Identity ();
  return voxelizeGripperFootprint (gripper_, primitive_in_map.inverse () * m.pose, primitive_in_map,
                                   map_resolution_);
}

Eigen::AlignedBox3f
pcl::GraspEnvelopeVisualizer::getFramingBounds () const
{
  Eigen::AlignedBox3f bounds;
  if (has_primitive_)
  {
    // The outer shell: distance/radius axis max, height/inclination ranges.
    const auto& a0 = primitive_.getAxis (0);
    const auto& a2 = primitive_.getAxis (2);
    const float r = a0.max;
    Eigen::AlignedBox3f local;
    if (primitive_.getType () == PrimitiveShape::CYLINDER)
      local = Eigen::AlignedBox3f (Eigen::Vector3f (-r, -r, a2.min), Eigen::Vector3f (r, r, a2.max));
    else
    {
      const float z_lo = r * std::cos (a2.max), z_hi = r * std::cos (a2.min);
      local = Eigen::AlignedBox3f (Eigen::Vector3f (-r, -r, std::min (z_lo, 0.f)),
                                   Eigen::Vector3f (r, r, std::max (z_hi, 0.f)));
    }
    for (int c = 0; c < 8; ++c)
      bounds.extend (primitive_.getPose () * local.corner (static_cast<Eigen::AlignedBox3f::CornerType> (c)));
  }
  for (const auto& glyph : getMemberGlyphs ())
    for (const OrientedBox* box : glyph.boxes ())
      for (const auto& c : box->corners ())
        bounds.extend (c);
  return bounds;
}

std::string
pcl::GraspEnvelopeVisualizer::getCaption () const
{
  std::ostringstream s;
  s.setf (std::ios::fixed);
  s.precision (2);
  if (envelopes_.empty ())
  {
    s << "no envelopes";
    return s.str ();
  }
  const GraspEnvelope& e = envelopes_[current_envelope_];
  s << "envelope " << current_envelope_ + 1 << "/" << envelopes_.size () << " (rank " << e.rank
    << ")   Q = " << e.quality << "   q in [" << e.q_min << ", " << e.q_max << "] rad   " << e.samples.size ()
    << " members";
  if (!e.samples.empty ())
  {
    const GraspEnvelopeMember& m = e.samples[current_sample_];
    s << "\nsample " << formatIndex (m.index) << "   q in [" << m.q_min << ", " << m.q_max
      << "] rad   footprint: palm red, fingers blue";
  }
  return s.str ();
}

// --------------------------------------------------------------------- rendering

bool
pcl::GraspEnvelopeVisualizer::isDisplayAvailable (std::string* why)
{
  const char* display = std::getenv ("DISPLAY");
  if (!display || !*display)
  {
    if (why)
      *why = "DISPLAY is not set (no X server; run under xvfb-run -a -s \"-screen 0 1280x1024x24\")";
    return false;
  }
  Display* connection = openDisplayWithRetry ();
  if (!connection)
  {
    if (why)
      *why = std::string ("cannot connect to the X server at DISPLAY=") + display;
    return false;
  }
  XCloseDisplay (connection);
  return true;
}

bool
pcl::GraspEnvelopeVisualizer::ensureViewer (bool offscreen)
{
  if (impl_->viewer && impl_->offscreen == offscreen)
    return true;
  std::string why;
  if (!isDisplayAvailable (&why))
  {
    PCL_ERROR ("[pcl::GraspEnvelopeVisualizer] cannot render: %s\n", why.c_str ());
    return false;
  }
  // VTK 9 warns about deprecated shader accessors on every first render; keep errors only.
  vtkLogger::SetStderrVerbosity (vtkLogger::VERBOSITY_ERROR);
  impl_->actors.clear ();
  impl_->viewer.reset ();
  if (!impl_->display)
    impl_->display = openDisplayWithRetry ();
  if (!impl_->display)
  {
    PCL_ERROR ("[pcl::GraspEnvelopeVisualizer] cannot render: cannot connect to the X server at DISPLAY=%s\n",
               std::getenv ("DISPLAY"));
    return false;
  }
  // The window is given our connection before PCLVisualizer asks it for the screen size, so
  // VTK never opens (and never aborts on) a connection of its own.
  auto renderer = vtkSmartPointer<vtkRenderer>::New ();
  auto window = vtkSmartPointer<vtkRenderWindow>::New ();
  window->SetDisplayId (impl_->display);
  impl_->viewer.reset (
    new pcl::visualization::PCLVisualizer (renderer, window, "pcl_grasp_envelope", !offscreen));
  impl_->offscreen = offscreen;
  impl_->static_drawn = false;
  impl_->camera_placed = false;
  if (offscreen)
    window->SetOffScreenRendering (1);
  window->SetSize (width_, height_);
  impl_->viewer->setBackgroundColor (1.0, 1.0, 1.0);
  if (!offscreen)
    impl_->viewer->registerKeyboardCallback ([this] (const pcl::visualization::KeyboardEvent& event)
                                             { onKey (event); });
  return true;
}

void
pcl::GraspEnvelopeVisualizer::drawStatic ()
{
  Impl& impl = *impl_;
  // Scene mesh, colored by instance.
  if (mesh_)
  {
    std::size_t dropped = 0;
    auto poly = grasp_envelope::viewer_geometry::makeMeshPolyData (*mesh_, &dropped);
    if (dropped > 0)
      PCL_WARN ("[pcl::GraspEnvelopeVisualizer] %zu of %zu mesh polygons were not drawn "
                "(fewer than 3 vertices, indices out of range or non-finite vertices)\n",
                dropped, mesh_->polygons.size ());
    auto actor = makeActor (poly);
    actor->GetProperty ()->SetInterpolationToGouraud ();
    // Some ambient light keeps surfaces seen at grazing angles (the table) readable.
    actor->GetProperty ()->SetAmbient (0.35);
    actor->GetProperty ()->SetDiffuse (0.7);
    impl.setActor ("mesh", actor);
  }
  else
    impl.removeActor ("mesh");

  // Optional cloud, with its labels or colors.
  impl.viewer->removePointCloud ("cloud");
  if (cloud_ && cloud_->width * cloud_->height > 0)
  {
    using Cloud2 = pcl::PCLPointCloud2;
    auto geometry = std::make_shared<pcl::visualization::PointCloudGeometryHandlerXYZ<Cloud2>> (cloud_);
    pcl::visualization::PointCloudColorHandler<Cloud2>::ConstPtr color;
    if (pcl::getFieldIndex (*cloud_, "label") >= 0)
      color = std::make_shared<pcl::visualization::PointCloudColorHandlerLabelField<Cloud2>> (cloud_);
    else if (pcl::getFieldIndex (*cloud_, "rgb") >= 0 || pcl::getFieldIndex (*cloud_, "rgba") >= 0)
      color = std::make_shared<pcl::visualization::PointCloudColorHandlerRGBField<Cloud2>> (cloud_);
    else
      color = std::make_shared<pcl::visualization::PointCloudColorHandlerCustom<Cloud2>> (cloud_, 90, 90, 90);
    impl.viewer->addPointCloud (cloud_, geometry, color, Eigen::Vector4f::Zero (),
                                Eigen::Quaternionf::Identity (), "cloud");
    impl.viewer->setPointCloudRenderingProperties (pcl::visualization::PCL_VISUALIZER_POINT_SIZE, 2, "cloud");
  }

  // Target primitive: axis and inner/outer shell outlines (Sec. III-A).
  if (has_primitive_)
  {
    LineBuilder lines;
    const Eigen::Isometry3f& T = primitive_.getPose ();
    const auto& a0 = primitive_.getAxis (0);
    const auto& a1 = primitive_.getAxis (1);
    const auto& a2 = primitive_.getAxis (2);
    const std::vector<float> angles = angleSamples (a1, 96);
    if (primitive_.getType () == PrimitiveShape::CYLINDER)
    {
      const float margin = 0.25f * (a2.max - a2.min) + 0.02f;
      lines.polyline (
        {T * Eigen::Vector3f (0, 0, a2.min - margin), T * Eigen::Vector3f (0, 0, a2.max + margin)},
        kAxisColor);
      for (const float d : {a0.min, a0.max})
        for (const float h : {a2.min, a2.max})
        {
          std::vector<Eigen::Vector3f> ring;
          for (const float a : angles)
            ring.push_back (T * Eigen::Vector3f (d * std::cos (a), d * std::sin (a), h));
          lines.polyline (ring, kPrimitiveColor);
        }
      for (int s = 0; s < 8; ++s)
      {
        const float a = angles[s * (angles.size () - 1) / 8];
        lines.polyline ({T * Eigen::Vector3f (a0.max * std::cos (a), a0.max * std::sin (a), a2.min),
                         T * Eigen::Vector3f (a0.max * std::cos (a), a0.max * std::sin (a), a2.max)},
                        kPrimitiveColor);
      }
    }
    else
    {
      lines.polyline ({T * Eigen::Vector3f (0, 0, -0.05f), T * Eigen::Vector3f (0, 0, a0.max + 0.05f)},
                      kAxisColor);
      auto point = [&] (float r, float phi, float theta)
      {
        return T
               * Eigen::Vector3f (r * std::sin (theta) * std::cos (phi),
                                  r * std::sin (theta) * std::sin (phi), r * std::cos (theta));
      };
      for (const float r : {a0.min, a0.max})
      {
        for (int p = 0; p <= 4; ++p) // parallels
        {
          const float theta = a2.min + (a2.max - a2.min) * static_cast<float> (p) / 4.f;
          std::vector<Eigen::Vector3f> ring;
          for (const float phi : angles)
            ring.push_back (point (r, phi, theta));
          lines.polyline (ring, kPrimitiveColor);
        }
        for (int s = 0; s < 8; ++s) // meridians
        {
          const float phi = angles[s * (angles.size () - 1) / 8];
          std::vector<Eigen::Vector3f> meridian;
          for (int t = 0; t <= 24; ++t)
            meridian.push_back (point (r, phi, a2.min + (a2.max - a2.min) * static_cast<float> (t) / 24.f));
          lines.polyline (meridian, kPrimitiveColor);
        }
      }
    }
    auto actor = makeActor (lines.polyData ());
    actor->GetProperty ()->SetLineWidth (2.f);
    actor->GetProperty ()->LightingOff ();
    impl.setActor ("primitive", actor);
  }
  else
    impl.removeActor ("primitive");
  impl.static_drawn = true;
}

void
pcl::GraspEnvelopeVisualizer::drawSelection ()
{
  Impl& impl = *impl_;
  // Members as outlines (a solid cluster of dozens of grippers hides everything behind it).
  std::vector<OrientedBox> member_boxes;
  std::vector<Rgb> member_colors;
  for (const auto& glyph : getMemberGlyphs ())
  {
    member_boxes.push_back (glyph.palm);
    member_colors.push_back (kMemberPalmColor);
    member_boxes.push_back (glyph.finger_plus);
    member_colors.push_back (kMemberFingerColor);
    member_boxes.push_back (glyph.finger_minus);
    member_colors.push_back (kMemberFingerColor);
  }
  if (!member_boxes.empty ())
  {
    auto actor = makeActor (grasp_envelope::viewer_geometry::makeBoxesPolyData (member_boxes, member_colors));
    actor->GetProperty ()->SetRepresentationToWireframe ();
    actor->GetProperty ()->LightingOff ();
    actor->GetProperty ()->SetOpacity (0.4);
    impl.setActor ("members", actor);
  }
  else
    impl.removeActor ("members");

  GripperGlyph sample;
  if (getSampleGlyph (sample))
  {
    auto actor = makeActor (grasp_envelope::viewer_geometry::makeBoxesPolyData (
      {sample.palm, sample.finger_plus, sample.finger_minus}, {kPalmColor, kFingerColor, kFingerColor}));
    impl.setActor ("sample", actor);

    const std::vector<FootprintCell> cells = getSampleFootprint ();
    std::vector<Eigen::Vector3f> centers;
    std::vector<Rgb> colors;
    for (const auto& c : cells)
    {
      centers.push_back (c.center);
      colors.push_back (c.part == FootprintCell::Part::PALM
                          ? kFootprintPalmColor
                          : fingerFootprintColor (c.openings.lo, gripper_.getOpeningMax ()));
    }
    const Eigen::Matrix3f axes
      = has_primitive_ ? Eigen::Matrix3f (primitive_.getPose ().linear ()) : Eigen::Matrix3f::Identity ();
    // Slightly shrunken cubes so neighbouring cells read as a grid.
    auto footprint = makeActor (
      grasp_envelope::viewer_geometry::makeCubesPolyData (centers, axes, 0.8f * map_resolution_, colors));
    footprint->GetProperty ()->SetOpacity (0.35);
    impl.setActor ("footprint", footprint);
  }
  else
  {
    impl.removeActor ("sample");
    impl.removeActor ("footprint");
  }

  const std::string caption = getCaption ();
  if (!impl.viewer->updateText (caption, 10, 30, 14, 0.1, 0.1, 0.1, "caption"))
    impl.viewer->addText (caption, 10, 30, 14, 0.1, 0.1, 0.1, "caption");
}

void
pcl::GraspEnvelopeVisualizer::placeCamera ()
{
  Eigen::AlignedBox3f bounds = getFramingBounds ();
  vtkRenderer* renderer = impl_->renderer ();
  if (bounds.isEmpty ())
  {
    // Only a mesh or a cloud: let VTK frame everything.
    renderer->ResetCamera ();
    impl_->camera_placed = true;
    return;
  }
  const Eigen::Vector3f center = bounds.center ();
  const float radius = std::max (0.5f * bounds.diagonal ().norm (), 0.05f);
  const Eigen::Vector3f up
    = has_primitive_ ? Eigen::Vector3f (primitive_.getPose ().linear ().col (2)) : Eigen::Vector3f::UnitZ ();

  // Look from the side the envelope's postures come from (their mean approach axis points
  // towards the object), turned 70° about the up axis and raised, so object, glyphs and
  // footprint overlap as little as possible.
  Eigen::Vector3f approach = Eigen::Vector3f::Zero ();
  if (!envelopes_.empty ())
    for (const auto& m : envelopes_[current_envelope_].samples)
      approach += m.pose.linear ().col (2);
  Eigen::Vector3f side = -(approach - approach.dot (up) * up);
  if (side.norm () < 1e-3f)
  {
    side = up.unitOrthogonal ();
  }
  side.normalize ();
  side = Eigen::AngleAxisf (static_cast<float> (70.0 * M_PI / 180.0), up) * side;
  const Eigen::Vector3f direction = (side + 0.8f * up).normalized ();
  // 30° is PCLVisualizer's view angle; keep the bounding sphere inside it with a margin.
  const float distance = 1.1f * radius / std::sin (static_cast<float> (15.0 * M_PI / 180.0));
  const Eigen::Vector3f eye = center + distance * direction;
  impl_->viewer->setCameraPosition (eye.x (), eye.y (), eye.z (), center.x (), center.y (), center.z (),
                                    up.x (), up.y (), up.z ());
  renderer->ResetCameraClippingRange ();
  impl_->camera_placed = true;
}

bool
pcl::GraspEnvelopeVisualizer::renderToFile (const std::string& png_path)
{
  if (png_path.empty ())
  {
    PCL_ERROR ("[pcl::GraspEnvelopeVisualizer::renderToFile] empty output path\n");
    return false;
  }
  const std::filesystem::path parent = std::filesystem::path (png_path).parent_path ();
  std::error_code ec;
  if (!parent.empty () && !std::filesystem::is_directory (parent, ec))
  {
    PCL_ERROR ("[pcl::GraspEnvelopeVisualizer::renderToFile] cannot write %s: the directory %s "
               "does not exist\n",
               png_path.c_str (), parent.string ().c_str ());
    return false;
  }
  if (!ensureViewer (true))
    return false;
  if (!impl_->static_drawn)
    drawStatic ();
  drawSelection ();
  vtkRenderWindow* window = impl_->viewer->getRenderWindow ();
  window->SetSize (width_, height_);
  placeCamera ();
  window->Render ();

  auto grab = vtkSmartPointer<vtkWindowToImageFilter>::New ();
  grab->SetInput (window);
  grab->SetInputBufferTypeToRGB ();
  grab->ReadFrontBufferOff ();
  grab->Update ();
  auto writer = vtkSmartPointer<vtkPNGWriter>::New ();
  writer->SetFileName (png_path.c_str ());
  writer->SetInputConnection (grab->GetOutputPort ());
  writer->Write ();
  if (writer->GetErrorCode () != 0 || !std::filesystem::exists (png_path, ec))
  {
    PCL_ERROR ("[pcl::GraspEnvelopeVisualizer::renderToFile] could not write %s\n", png_path.c_str ());
    return false;
  }
  return true;
}

void
pcl::GraspEnvelopeVisualizer::onKey (const pcl::visualization::KeyboardEvent& event)
{
  if (!event.keyDown ())
    return;
  const std::string key = event.getKeySym ();
  int envelope_step = 0, sample_step = 0;
  if (key == "period")
    envelope_step = 1;
  else if (key == "comma")
    envelope_step = -1;
  else if (key == "bracketright")
    sample_step = 1;
  else if (key == "bracketleft")
    sample_step = -1;
  else
    return;
  if (envelope_step != 0)
  {
    stepEnvelope (envelope_step);
    placeCamera ();
  }
  else
    stepSample (sample_step);
  drawSelection ();
  impl_->viewer->getRenderWindow ()->Render ();
}

bool
pcl::GraspEnvelopeVisualizer::spin ()
{
  if (!ensureViewer (false))
    return false;
  if (!impl_->static_drawn)
    drawStatic ();
  drawSelection ();
  placeCamera ();
  impl_->viewer->spin ();
  return true;
}
