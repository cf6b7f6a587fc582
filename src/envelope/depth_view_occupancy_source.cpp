#include <pcl_grasp_envelope/common/cell_key.h>
#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/common/pose_utils.h>
#include <pcl_grasp_envelope/envelope/depth_view_occupancy_source.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "depth_view_classification.h"

namespace
{

// Marks (NaN) the pixels that lie between a nearer and a farther neighbour by more than
// max(3 σ, 1 % of their depth); returns how many.
std::size_t
dropMixedPixels (const pcl::DepthSensorNoise& noise, pcl::DepthView& view)
{
  const int width = view.intrinsics.width, height = view.intrinsics.height;
  const std::vector<float> depth = view.depth;
  const auto at = [&] (int u, int v) { return depth[static_cast<std::size_t> (v) * width + u]; };
  std::size_t dropped = 0;
  for (int v = 1; v + 1 < height; ++v)
    for (int u = 1; u + 1 < width; ++u)
    {
      const float d = at (u, v);
      if (!(d > 0.f))
        continue;
      const float jump = std::max (3.f * noise.sigma (d, view.intrinsics.fx), 0.01f * d);
      bool nearer = false, farther = false;
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du)
        {
          const float n = at (u + du, v + dv);
          nearer = nearer || (n > 0.f && n < d - jump);
          farther = farther || (n > d + jump);
        }
      if (nearer && farther)
      {
        view.depth[static_cast<std::size_t> (v) * width + u] = std::numeric_limits<float>::quiet_NaN ();
        ++dropped;
      }
    }
  return dropped;
}

} // namespace

pcl::DepthViewOccupancySource::DepthViewOccupancySource () = default;
pcl::DepthViewOccupancySource::~DepthViewOccupancySource () = default;

bool
pcl::DepthViewOccupancySource::fail (const char* where, const std::string& message)
{
  return grasp_envelope::reportError (where, message, &last_error_);
}

void
pcl::DepthViewOccupancySource::forget ()
{
  prepared_.reset ();
  statistics_ = Statistics ();
}

bool
pcl::DepthViewOccupancySource::setParameters (const Parameters& p)
{
  last_error_.clear ();
  const float values[] = {p.free_space_sigmas, p.see_through_sigmas, p.log_odds_hit,  p.log_odds_miss,
                          p.min_depth,         p.max_depth,          p.segment_reach, p.max_target_bound};
  for (const float v : values)
    if (!std::isfinite (v))
      return fail ("pcl::DepthViewOccupancySource::setParameters", "a setting is not finite");
  if (p.free_space_sigmas < 0.f || p.see_through_sigmas < 0.f || p.segment_reach < 0.f
      || p.max_target_bound < 0.f || p.see_through_radius < 0 || p.see_through_radius > 8)
    return fail ("pcl::DepthViewOccupancySource::setParameters",
                 "the margins must be >= 0 and the see-through radius in [0, 8] pixels");
  if (!(p.log_odds_hit > 0.f) || !(p.log_odds_miss < 0.f))
    return fail ("pcl::DepthViewOccupancySource::setParameters",
                 "a hit must raise the log-odds (> 0) and a miss lower it (< 0)");
  if (!(p.min_depth >= 0.f) || !(p.max_depth > p.min_depth))
    return fail ("pcl::DepthViewOccupancySource::setParameters", "the depth range is empty");
  parameters_ = p;
  forget ();
  return true;
}

bool
pcl::DepthViewOccupancySource::addView (const DepthView& view)
{
  last_error_.clear ();
  constexpr const char* where = "pcl::DepthViewOccupancySource::addView";
  std::string reason;
  if (!view.intrinsics.isValid (&reason))
    return fail (where, "invalid intrinsics: " + reason);
  const std::size_t pixels = static_cast<std::size_t> (view.intrinsics.width) * view.intrinsics.height;
  if (view.depth.size () != pixels)
    return fail (where, "the depth image has " + std::to_string (view.depth.size ())
                          + " values, the intrinsics " + std::to_string (pixels));
  if (!view.labels.empty () && view.labels.size () != pixels)
    return fail (where, "the label image has " + std::to_string (view.labels.size ())
                          + " values, the intrinsics " + std::to_string (pixels));
  if (!isRigidTransform (view.camera_to_map, 1e-3f, &reason))
    return fail (where, "the camera pose is not a rigid transform: " + reason);
  views_.push_back (view);
  if (parameters_.drop_mixed_pixels)
    mixed_pixels_ += dropMixedPixels (parameters_.noise, views_.back ());
  const CameraIntrinsics& K = view.intrinsics;
  for (int w = 0; w < K.height; ++w)
    for (int u = 0; u < K.width; ++u)
    {
      const float d = views_.back ().depth[static_cast<std::size_t> (w) * K.width + u];
      if (d >= parameters_.min_depth && d <= parameters_.max_depth)
        bounds_.extend (view.camera_to_map
                        * Eigen::Vector3f ((u - K.cx) * d / K.fx, (w - K.cy) * d / K.fy, d));
    }
  forget ();
  return true;
}

void
pcl::DepthViewOccupancySource::setTarget (std::uint32_t id, const std::vector<Eigen::Vector3f>& surface)
{
  target_id_ = id;
  target_surface_.clear ();
  for (const auto& p : surface)
    if (p.allFinite ())
      target_surface_.push_back (p);
  forget ();
}

void
pcl::DepthViewOccupancySource::setSurfaces (const std::vector<LabelledSurface>& surfaces)
{
  surfaces_ = surfaces;
  forget ();
}

void
pcl::DepthViewOccupancySource::setSupportPlane (const Eigen::Vector4f& plane, float clearance)
{
  has_support_ = plane.allFinite () && plane.head<3> ().norm () > 1e-6f && std::isfinite (clearance);
  if (has_support_)
  {
    support_ = plane / plane.head<3> ().norm ();
    support_clearance_ = clearance;
  }
  forget ();
}

void
pcl::DepthViewOccupancySource::setTargetSolid (PrimitiveShape shape, const Eigen::Isometry3f& pose,
                                               float radius, float height)
{
  has_solid_
    = std::isfinite (radius) && radius > 0.f && std::isfinite (height) && pose.matrix ().allFinite ();
  solid_shape_ = shape;
  solid_pose_ = pose;
  solid_radius_ = radius;
  solid_height_ = shape == PrimitiveShape::SPHERE ? 2.f * radius : height;
  forget ();
}

bool
pcl::DepthViewOccupancySource::prepare (const Eigen::AlignedBox3f& region, float resolution, int subdivision)
{
  last_error_.clear ();
  constexpr const char* where = "pcl::DepthViewOccupancySource::prepare";
  if (region.isEmpty () || !region.min ().allFinite () || !region.max ().allFinite ())
    return fail (where, "the region is empty or not finite");
  if (!std::isfinite (resolution) || !(resolution > 0.f) || subdivision < 1 || subdivision > 8)
    return fail (where, "the resolution must be positive and the subdivision in [1, 8]");
  if (views_.empty ())
    return fail (where, "no view: call addView() first");
  const double cells = static_cast<double> (region.sizes ().prod ())
                       / (static_cast<double> (resolution) * resolution * resolution);
  if (!(cells <= 5e7))
    return fail (where, "the region holds " + std::to_string (cells) + " cells (at most 5e7)");
  auto c = std::make_unique<Classification> ();
  const grasp_envelope::detail::DepthViewInputs in{
    views_,       parameters_,   target_id_,         target_surface_, surfaces_,
    has_support_, support_,      support_clearance_, has_solid_,      solid_shape_,
    solid_pose_,  solid_radius_, solid_height_};
  grasp_envelope::detail::classifyDepthViews (in, region, resolution, subdivision, *c);
  statistics_ = c->statistics;
  statistics_.mixed_pixels = mixed_pixels_;
  prepared_ = std::move (c);
  prepared_subdivision_ = subdivision;
  return true;
}

const pcl::DepthViewOccupancySource::Classification*
pcl::DepthViewOccupancySource::classificationFor (const Eigen::AlignedBox3f& region, float resolution,
                                                  std::unique_ptr<Classification>& fresh) const
{
  if (prepared_ && prepared_->resolution == resolution && prepared_->region.contains (region))
    return prepared_.get ();
  if (views_.empty () || region.isEmpty () || !region.min ().allFinite () || !region.max ().allFinite ()
      || !std::isfinite (resolution) || !(resolution > 0.f))
    return nullptr;
  const double cells = static_cast<double> (region.sizes ().prod ())
                       / (static_cast<double> (resolution) * resolution * resolution);
  if (!(cells <= 5e7))
    return nullptr;
  fresh = std::make_unique<Classification> ();
  const grasp_envelope::detail::DepthViewInputs in{
    views_,       parameters_,   target_id_,         target_surface_, surfaces_,
    has_support_, support_,      support_clearance_, has_solid_,      solid_shape_,
    solid_pose_,  solid_radius_, solid_height_};
  grasp_envelope::detail::classifyDepthViews (in, region, resolution, prepared_ ? prepared_subdivision_ : 1,
                                              *fresh);
  return fresh.get ();
}

bool
pcl::DepthViewOccupancySource::getCells (const Eigen::AlignedBox3f& region, float resolution,
                                         bool include_unknown, std::vector<OccupancyCell>& cells) const
{
  std::unique_ptr<Classification> fresh;
  const Classification* c = classificationFor (region, resolution, fresh);
  if (!c)
    return grasp_envelope::reportError ("pcl::DepthViewOccupancySource::getCells",
                                        "the region is empty, not finite or too large, the resolution is not "
                                        "positive, or there is no view");
  for (const auto& [key, cell] : c->coarse)
  {
    if (!include_unknown && cell.label == CellLabel::UNKNOWN)
      continue;
    const Eigen::Vector3i index = grasp_envelope::unpackCellKey (key);
    if (region.contains (((index.cast<float> ().array () + 0.5f) * resolution).matrix ()))
      cells.push_back ({index, cell.label});
  }
  return true;
}

pcl::CellLabel
pcl::DepthViewOccupancySource::labelAt (const Eigen::Vector3f& point_map, float resolution) const
{
  if (!point_map.allFinite () || !(resolution > 0.f))
    return CellLabel::FREE;
  const Eigen::Vector3i index = (point_map / resolution).array ().floor ().cast<int> ();
  const Eigen::Vector3f lo = index.cast<float> () * resolution;
  const Eigen::AlignedBox3f box (lo.array () + 0.25f * resolution, lo.array () + 0.75f * resolution);
  std::unique_ptr<Classification> fresh;
  const Classification* c = classificationFor (box, resolution, fresh);
  if (!c)
    return CellLabel::FREE;
  const auto it = c->coarse.find (grasp_envelope::packCellKey (index));
  return it == c->coarse.end () ? CellLabel::FREE : it->second.label;
}

void
pcl::DepthViewOccupancySource::getTargetSurfacePoints (const Eigen::AlignedBox3f& region,
                                                       std::vector<Eigen::Vector3f>& points) const
{
  if (!target_surface_.empty ())
  {
    for (const auto& p : target_surface_)
      if (region.contains (p))
        points.push_back (p);
    return;
  }
  if (!prepared_)
    return;
  for (const auto& m : prepared_->points)
    if (m.kept && m.label == CellLabel::TARGET && !m.uncertain_target && region.contains (m.p))
      points.push_back (m.p);
}

void
pcl::DepthViewOccupancySource::getTargetShadow (const std::vector<Eigen::Vector3i>& cells, float resolution,
                                                std::vector<std::uint8_t>& in_shadow) const
{
  in_shadow.assign (cells.size (), 0);
  if (!prepared_ || !(resolution > 0.f))
    return;
  for (std::size_t i = 0; i < cells.size (); ++i)
  {
    const Eigen::Vector3f centre = (cells[i].cast<float> ().array () + 0.5f) * resolution;
    bool seen = false, shadowed = true;
    for (std::size_t v = 0; v < views_.size () && shadowed; ++v)
    {
      const DepthView& view = views_[v];
      const Eigen::Vector3f c = view.camera_to_map.inverse () * centre;
      float uf, vf;
      if (!(c.z () > parameters_.min_depth) || !view.intrinsics.project (c, uf, vf))
        continue;
      const int u = static_cast<int> (std::floor (uf + 0.5f)), w = static_cast<int> (std::floor (vf + 0.5f));
      if (u < 0 || w < 0 || u >= view.intrinsics.width || w >= view.intrinsics.height)
        continue;
      const std::size_t pixel = static_cast<std::size_t> (w) * view.intrinsics.width + u;
      const float d = view.depth[pixel];
      if (!(d > 0.f) || !(c.z () > d))
        continue; // no return, or the cell lies in front of the surface: this view hides nothing
      seen = true;
      shadowed = prepared_->pixel_kind[v][pixel] == 1;
    }
    in_shadow[i] = seen && shadowed ? 1 : 0;
  }
}

bool
pcl::DepthViewOccupancySource::getSubCells (const std::vector<OccupancyCell>& coarse, float resolution,
                                            int subdivision, bool include_unknown,
                                            std::vector<OccupancyCell>& fine,
                                            std::vector<std::uint32_t>& begin) const
{
  if (!prepared_ || prepared_->resolution != resolution || prepared_->subdivision != subdivision)
    return OccupancySource::getSubCells (coarse, resolution, subdivision, include_unknown, fine, begin);
  fine.clear ();
  begin.assign (1, 0);
  const std::size_t all = static_cast<std::size_t> (subdivision) * subdivision * subdivision;
  for (const OccupancyCell& c : coarse)
  {
    const auto it = prepared_->coarse.find (grasp_envelope::packCellKey (c.index));
    if (it != prepared_->coarse.end ())
    {
      const grasp_envelope::detail::ClassifiedCell& cell = it->second;
      if (cell.fine_begin == cell.fine_end && cell.label != c.label)
        // uniform here, but the caller labels it otherwise: list its fine cells for it to relabel
        for (std::size_t n = 0; n < all; ++n)
          fine.push_back ({c.index * subdivision
                             + Eigen::Vector3i (static_cast<int> (n % subdivision),
                                                static_cast<int> ((n / subdivision) % subdivision),
                                                static_cast<int> (n / (subdivision * subdivision))),
                           cell.label});
      for (std::uint32_t n = cell.fine_begin; n < cell.fine_end; ++n)
        if (include_unknown || prepared_->fine[n].label != CellLabel::UNKNOWN)
          fine.push_back (prepared_->fine[n]);
    }
    begin.push_back (static_cast<std::uint32_t> (fine.size ()));
  }
  return true;
}

void
pcl::DepthViewOccupancySource::getDiscountedPoints (std::vector<DiscountedPoint>& points) const
{
  points.clear ();
  if (!prepared_)
    return;
  for (const auto& m : prepared_->points)
    if (!m.kept && prepared_->region.contains (m.p))
      points.push_back ({m.p, m.view, m.hits, m.misses});
}
