#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/visualization/grasp_envelope_visualizer.h>

#include <pcl/console/print.h>

#include <algorithm>
#include <filesystem>

#include "vtk_envelope_view.h"
#include "x11_display.h"

// What is drawn comes from EnvelopeSelection and viewer_geometry (plain data); this file only
// composes it and hands it to the VTK view. It includes no VTK and no X11 header.

namespace vg = pcl::grasp_envelope::viewer_geometry;

pcl::GraspEnvelopeVisualizer::GraspEnvelopeVisualizer () = default;

pcl::GraspEnvelopeVisualizer::~GraspEnvelopeVisualizer ()
{
  view_.reset (); // before the X connection it draws on
}

bool
pcl::GraspEnvelopeVisualizer::fail (const char* where, const std::string& message)
{
  return grasp_envelope::reportError (where, message, &last_error_);
}

bool
pcl::GraspEnvelopeVisualizer::keepError (const std::string& message)
{
  // Found and logged by the part that failed (the selection).
  last_error_ = message;
  return false;
}

// ------------------------------------------------------------------------ inputs

void
pcl::GraspEnvelopeVisualizer::setSceneMesh (const pcl::PolygonMesh::ConstPtr& mesh)
{
  mesh_ = mesh;
  scene_drawn_ = false;
}

void
pcl::GraspEnvelopeVisualizer::setCloud (const pcl::PCLPointCloud2::ConstPtr& cloud)
{
  cloud_ = cloud;
  scene_drawn_ = false;
}

void
pcl::GraspEnvelopeVisualizer::setPrimitive (const GraspEnvelopePrimitive& primitive)
{
  primitive_ = primitive;
  has_primitive_ = true;
  scene_drawn_ = false;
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
  last_error_.clear ();
  if (!selection_.setEnvelopes (envelopes))
    return keepError (selection_.getLastError ());
  if (!envelopes.empty ())
  {
    primitive_ = envelopes.front ().primitive;
    has_primitive_ = true;
    scene_drawn_ = false;
  }
  return true;
}

bool
pcl::GraspEnvelopeVisualizer::setEnvelopeSet (const GraspEnvelopeSet& set)
{
  if (!setEnvelopes (set.envelopes))
    return false;
  setPrimitive (set.primitive);
  setGripper (set.gripper);
  if (set.map_resolution > 0.f)
    setMapResolution (set.map_resolution);
  return true;
}

bool
pcl::GraspEnvelopeVisualizer::loadEnvelopeFile (const std::string& path)
{
  last_error_.clear ();
  GraspEnvelopeSet set;
  if (!set.load (path))
  {
    last_error_ = set.getLastError (); // already logged by the reader
    return false;
  }
  return setEnvelopeSet (set);
}

// --------------------------------------------------------------------- selection

bool
pcl::GraspEnvelopeVisualizer::setCurrentEnvelope (std::size_t position)
{
  last_error_.clear ();
  return selection_.setCurrentEnvelope (position) || keepError (selection_.getLastError ());
}

bool
pcl::GraspEnvelopeVisualizer::setCurrentEnvelopeByRank (int rank)
{
  last_error_.clear ();
  return selection_.setCurrentEnvelopeByRank (rank) || keepError (selection_.getLastError ());
}

bool
pcl::GraspEnvelopeVisualizer::setSample (const Index& index)
{
  last_error_.clear ();
  return selection_.setSample (index) || keepError (selection_.getLastError ());
}

// ---------------------------------------------------------------------- geometry

std::vector<pcl::GripperGlyph>
pcl::GraspEnvelopeVisualizer::getMemberGlyphs () const
{
  std::vector<GripperGlyph> glyphs;
  const GraspEnvelope* envelope = selection_.getEnvelope ();
  for (const std::size_t i : selection_.getDrawnMembers (max_glyphs_))
    glyphs.push_back (vg::makeMemberGlyph (gripper_, envelope->samples[i]));
  return glyphs;
}

bool
pcl::GraspEnvelopeVisualizer::getSampleGlyph (GripperGlyph& glyph) const
{
  const GraspEnvelopeMember* sample = selection_.getSample ();
  if (!sample)
    return false;
  glyph = vg::makeMemberGlyph (gripper_, *sample);
  return true;
}

std::vector<pcl::FootprintCell>
pcl::GraspEnvelopeVisualizer::getSampleFootprint () const
{
  const GraspEnvelopeMember* sample = selection_.getSample ();
  if (!sample)
    return {};
  // The collision map's grid lives in the primitive frame (Sec. III-B); without a primitive
  // the map frame stands in for it.
  const Eigen::Isometry3f primitive_in_map
    = has_primitive_ ? primitive_.getPose () : Eigen::Isometry3f::Identity ();
  return voxelizeGripperFootprint (gripper_, primitive_in_map.inverse () * sample->pose, primitive_in_map,
                                   map_resolution_);
}

Eigen::AlignedBox3f
pcl::GraspEnvelopeVisualizer::getFramingBounds () const
{
  return vg::framingBounds (has_primitive_ ? &primitive_ : nullptr, getMemberGlyphs ());
}

vg::CameraView
pcl::GraspEnvelopeVisualizer::getCameraView () const
{
  const Eigen::Vector3f up
    = has_primitive_ ? Eigen::Vector3f (primitive_.getPose ().linear ().col (2)) : Eigen::Vector3f::UnitZ ();
  Eigen::Vector3f approach = Eigen::Vector3f::Zero ();
  if (const GraspEnvelope* envelope = selection_.getEnvelope ())
    for (const auto& m : envelope->samples)
      approach += m.pose.linear ().col (2);
  return vg::frameCamera (getFramingBounds (), up, approach);
}

std::string
pcl::GraspEnvelopeVisualizer::getCaption () const
{
  return vg::makeCaption (selection_);
}

std::vector<vg::Layer>
pcl::GraspEnvelopeVisualizer::getSceneLayers () const
{
  std::vector<vg::Layer> layers;
  layers.push_back (
    {"mesh", mesh_ ? vg::makeMeshGeometry (*mesh_) : vg::MeshGeometry (), vg::meshAppearance ()});
  layers.push_back (
    {"cloud", cloud_ ? vg::makeCloudPoints (*cloud_) : vg::ColoredPoints (), vg::cloudAppearance ()});
  layers.push_back ({"primitive",
                     has_primitive_ ? vg::makePrimitiveOutline (primitive_) : vg::ColoredPolylines (),
                     vg::primitiveAppearance ()});
  return layers;
}

std::vector<vg::Layer>
pcl::GraspEnvelopeVisualizer::getSelectionLayers () const
{
  std::vector<vg::Layer> layers;
  layers.push_back ({"members",
                     vg::makeGlyphBoxes (getMemberGlyphs (), vg::kMemberPalmColor, vg::kMemberFingerColor),
                     vg::memberAppearance ()});
  GripperGlyph sample;
  vg::ColoredBoxes sample_boxes, footprint_boxes;
  if (getSampleGlyph (sample))
  {
    sample_boxes = vg::makeGlyphBoxes ({sample}, vg::kSamplePalmColor, vg::kSampleFingerColor);
    const Eigen::Matrix3f axes
      = has_primitive_ ? Eigen::Matrix3f (primitive_.getPose ().linear ()) : Eigen::Matrix3f::Identity ();
    // Slightly shrunken cubes so neighbouring cells read as a grid.
    footprint_boxes = vg::makeFootprintBoxes (getSampleFootprint (), axes, 0.8f * map_resolution_,
                                              gripper_.getOpeningMax ());
  }
  layers.push_back ({"sample", std::move (sample_boxes), vg::sampleAppearance ()});
  layers.push_back ({"footprint", std::move (footprint_boxes), vg::footprintAppearance ()});
  return layers;
}

// --------------------------------------------------------------------- rendering

bool
pcl::GraspEnvelopeVisualizer::isDisplayAvailable (std::string* error)
{
  return grasp_envelope::detail::X11Display::isAvailable (error);
}

bool
pcl::GraspEnvelopeVisualizer::openView (const char* where, bool offscreen)
{
  if (view_ && view_->isOpen () && view_->isOffscreen () == offscreen)
    return true;
  std::string why;
  if (!isDisplayAvailable (&why))
    return fail (where, "cannot render: " + why);
  if (!display_)
    display_ = std::make_shared<grasp_envelope::detail::X11Display> ();
  if (!display_->open (&why))
    return fail (where, "cannot render: " + why);
  view_.reset (new grasp_envelope::detail::VtkEnvelopeView);
  view_->open (display_, offscreen, width_, height_,
               [this] (const std::string& key_sym) { onKey (key_sym); });
  scene_drawn_ = false;
  return true;
}

void
pcl::GraspEnvelopeVisualizer::drawScene ()
{
  for (const auto& layer : getSceneLayers ())
  {
    const auto* mesh = std::get_if<vg::MeshGeometry> (&layer.geometry);
    if (mesh && mesh->dropped > 0)
      PCL_WARN ("[pcl::GraspEnvelopeVisualizer::drawScene] %zu of %zu mesh polygons were not drawn "
                "(fewer than 3 vertices, indices out of range or non-finite vertices)\n",
                mesh->dropped, mesh_->polygons.size ());
    view_->setLayer (layer);
  }
  scene_drawn_ = true;
}

void
pcl::GraspEnvelopeVisualizer::drawSelection ()
{
  for (const auto& layer : getSelectionLayers ())
    view_->setLayer (layer);
  view_->setCaption (getCaption ());
}

bool
pcl::GraspEnvelopeVisualizer::renderToFile (const std::string& png_path)
{
  const char* where = "pcl::GraspEnvelopeVisualizer::renderToFile";
  last_error_.clear ();
  if (png_path.empty ())
    return fail (where, "empty output path");
  const std::filesystem::path parent = std::filesystem::path (png_path).parent_path ();
  std::error_code ec;
  if (!parent.empty () && !std::filesystem::is_directory (parent, ec))
    return fail (where,
                 "cannot write " + png_path + ": the directory " + parent.string () + " does not exist");
  if (!openView (where, true))
    return false;
  if (!scene_drawn_)
    drawScene ();
  drawSelection ();
  view_->setSize (width_, height_);
  view_->setCamera (getCameraView ());
  if (!view_->writePng (png_path))
    return fail (where, "could not write " + png_path);
  return true;
}

void
pcl::GraspEnvelopeVisualizer::onKey (const std::string& key_sym)
{
  const EnvelopeSelection::Change change = selection_.applyKey (key_sym);
  if (change == EnvelopeSelection::Change::NONE)
    return;
  if (change == EnvelopeSelection::Change::ENVELOPE)
    view_->setCamera (getCameraView ());
  drawSelection ();
  view_->render ();
}

bool
pcl::GraspEnvelopeVisualizer::spin ()
{
  last_error_.clear ();
  if (!openView ("pcl::GraspEnvelopeVisualizer::spin", false))
    return false;
  if (!scene_drawn_)
    drawScene ();
  drawSelection ();
  view_->setCamera (getCameraView ());
  view_->spin ();
  return true;
}
