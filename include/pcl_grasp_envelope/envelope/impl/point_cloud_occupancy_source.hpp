#pragma once

#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/envelope/point_cloud_occupancy_source.h>

#include <pcl/console/print.h>
#include <pcl/point_types.h>
#include <pcl/type_traits.h>

#include <algorithm>
#include <cmath>
#include <sstream>

template <typename PointT>
bool
pcl::PointCloudOccupancySource<PointT>::collect (std::vector<Eigen::Vector3f>& points,
                                                 std::vector<std::uint8_t>& target, std::string& reason) const
{
  if (!cloud_)
  {
    reason = "no input cloud";
    return false;
  }
  points.resize (cloud_->size ());
  for (std::size_t i = 0; i < cloud_->size (); ++i)
    points[i] = (*cloud_)[i].getVector3fMap ();
  target.clear ();
  if (!has_target_)
    return true;
  target.assign (cloud_->size (), 0);
  if (use_label_)
  {
    if (label_divisor_ == 0)
    {
      reason = "the label divisor must be positive";
      return false;
    }
    if constexpr (pcl::traits::has_label<PointT>::value)
    {
      for (std::size_t i = 0; i < cloud_->size (); ++i)
        target[i] = ((*cloud_)[i].label / label_divisor_ == target_label_) ? 1 : 0;
    }
    else
    {
      reason = "a target label was set but the point type has no label field";
      return false;
    }
  }
  else
  {
    for (const int idx : target_indices_)
    {
      if (idx < 0 || static_cast<std::size_t> (idx) >= cloud_->size ())
      {
        reason = "target index " + std::to_string (idx) + " is out of range (cloud has "
                 + std::to_string (cloud_->size ()) + " points)";
        return false;
      }
      target[idx] = 1;
    }
  }
  return true;
}

template <typename PointT>
bool
pcl::PointCloudOccupancySource<PointT>::voxelize (float resolution,
                                                  std::vector<grasp_envelope::detail::FlaggedCell>& cells,
                                                  const char* caller, std::string* error) const
{
  if (!(std::isfinite (resolution) && resolution > 0.f))
  {
    std::ostringstream message;
    message << "the resolution must be positive and finite (got " << resolution << ")";
    return grasp_envelope::reportError (caller, message.str (), error);
  }
  std::vector<Eigen::Vector3f> points;
  std::vector<std::uint8_t> target;
  std::string reason;
  if (!collect (points, target, reason))
    return grasp_envelope::reportError (caller, reason, error);
  grasp_envelope::detail::voxelizePoints (points, target, resolution, cells);
  return true;
}

template <typename PointT>
bool
pcl::PointCloudOccupancySource<PointT>::prepare (float resolution)
{
  last_error_.clear ();
  cache_.clear ();
  cache_resolution_ = 0.f;
  if (!voxelize (resolution, cache_, "pcl::PointCloudOccupancySource::prepare", &last_error_))
    return false;
  cache_resolution_ = resolution;
  std::vector<Eigen::Vector3f> points;
  std::vector<std::uint8_t> target;
  std::string ignored;
  target_point_count_ = 0;
  target_points_.clear ();
  view_ = grasp_envelope::detail::ViewRangeMap ();
  if (collect (points, target, ignored))
  {
    for (std::size_t i = 0; i < target.size (); ++i)
      if (target[i] && points[i].allFinite ())
        target_points_.push_back (points[i]);
    target_point_count_ = target_points_.size ();
    Eigen::Vector3f origin;
    Eigen::Quaternionf orientation;
    if (getViewpoint (origin, orientation))
      view_.build (points, target, origin, orientation, resolution);
  }
  return true;
}

template <typename PointT>
bool
pcl::PointCloudOccupancySource<PointT>::getViewpoint (Eigen::Vector3f& origin,
                                                      Eigen::Quaternionf& orientation) const
{
  if (vp_set_)
  {
    origin = vp_origin_;
    orientation = vp_orientation_;
    return true;
  }
  if (!cloud_)
    return false;
  origin = cloud_->sensor_origin_.template head<3> ();
  orientation = cloud_->sensor_orientation_;
  const bool default_pose
    = origin.isZero (0.f) && orientation.coeffs ().isApprox (Eigen::Quaternionf::Identity ().coeffs (), 0.f);
  if (!default_pose)
    return origin.allFinite () && orientation.coeffs ().allFinite () && orientation.norm () > 0.5f;
  // The default pose: a camera's own frame for an organized cloud, no viewpoint otherwise.
  return cloud_->height > 1;
}

template <typename PointT>
const pcl::grasp_envelope::detail::ViewRangeMap*
pcl::PointCloudOccupancySource<PointT>::view (float resolution,
                                              grasp_envelope::detail::ViewRangeMap& fresh) const
{
  if (cache_resolution_ == resolution && cache_resolution_ > 0.f)
    return view_.valid () ? &view_ : nullptr;
  Eigen::Vector3f origin;
  Eigen::Quaternionf orientation;
  std::vector<Eigen::Vector3f> points;
  std::vector<std::uint8_t> target;
  std::string ignored;
  if (!getViewpoint (origin, orientation) || !collect (points, target, ignored))
    return nullptr;
  fresh.build (points, target, origin, orientation, resolution);
  return fresh.valid () ? &fresh : nullptr;
}

template <typename PointT>
void
pcl::PointCloudOccupancySource<PointT>::getTargetSurfacePoints (const Eigen::AlignedBox3f& region,
                                                                std::vector<Eigen::Vector3f>& points) const
{
  if (cache_resolution_ > 0.f)
  {
    for (const auto& p : target_points_)
      if (region.contains (p))
        points.push_back (p);
    return;
  }
  std::vector<Eigen::Vector3f> all;
  std::vector<std::uint8_t> target;
  std::string ignored;
  if (!collect (all, target, ignored))
    return;
  for (std::size_t i = 0; i < target.size (); ++i)
    if (target[i] && all[i].allFinite () && region.contains (all[i]))
      points.push_back (all[i]);
}

template <typename PointT>
void
pcl::PointCloudOccupancySource<PointT>::getTargetShadow (const std::vector<Eigen::Vector3i>& cells,
                                                         float resolution,
                                                         std::vector<std::uint8_t>& in_shadow) const
{
  in_shadow.assign (cells.size (), 0);
  grasp_envelope::detail::ViewRangeMap fresh;
  // Cells finer than the prepared ones (the estimation's fine cells) are judged on the prepared
  // view: its bins are as wide as the sensor's rays are apart, finer bins would leave gaps.
  const bool finer = cache_resolution_ > 0.f && resolution < cache_resolution_;
  const grasp_envelope::detail::ViewRangeMap* v
    = !(std::isfinite (resolution) && resolution > 0.f)
        ? nullptr
        : (finer ? (view_.valid () ? &view_ : nullptr) : view (resolution, fresh));
  if (!v)
    return;
  for (std::size_t i = 0; i < cells.size (); ++i)
  {
    const Eigen::Vector3f centre = (cells[i].cast<float> ().array () + 0.5f) * resolution;
    in_shadow[i] = v->behind (centre, resolution) == 2 ? 1 : 0;
  }
}

template <typename PointT>
bool
pcl::PointCloudOccupancySource<PointT>::targetCentroid (Eigen::Vector3f& centroid) const
{
  std::vector<Eigen::Vector3f> points;
  std::vector<std::uint8_t> target;
  std::string ignored;
  if (!collect (points, target, ignored) || target.empty ())
    return false;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero ();
  std::size_t n = 0;
  for (std::size_t i = 0; i < points.size (); ++i)
    if (target[i] && points[i].allFinite ())
    {
      sum += points[i].cast<double> ();
      ++n;
    }
  if (n == 0)
    return false;
  centroid = (sum / static_cast<double> (n)).cast<float> ();
  return true;
}

template <typename PointT>
bool
pcl::PointCloudOccupancySource<PointT>::getFlaggedCells (
  const Eigen::AlignedBox3f& region, float resolution, bool include_unknown,
  std::vector<grasp_envelope::detail::FlaggedCell>& cells) const
{
  cells.clear ();
  if (region.isEmpty () || !region.min ().allFinite () || !region.max ().allFinite ())
    return grasp_envelope::reportError ("pcl::PointCloudOccupancySource::getCells",
                                        "the query region is empty or not finite");
  std::vector<grasp_envelope::detail::FlaggedCell> fresh;
  const std::vector<grasp_envelope::detail::FlaggedCell>* all = &cache_;
  if (cache_resolution_ != resolution)
  {
    if (!voxelize (resolution, fresh, "pcl::PointCloudOccupancySource::getCells", nullptr))
      return false;
    all = &fresh;
  }
  for (const auto& c : *all)
  {
    const Eigen::Vector3f centre = (c.index.cast<float> ().array () + 0.5f) * resolution;
    if (region.contains (centre))
      cells.push_back (c);
  }
  if (include_unknown)
  {
    grasp_envelope::detail::ViewRangeMap fresh_view;
    const grasp_envelope::detail::ViewRangeMap* v = view (resolution, fresh_view);
    if (v)
    {
      const std::vector<grasp_envelope::detail::FlaggedCell> occupied = cells;
      grasp_envelope::detail::appendUnknownCells (*v, region, resolution, occupied, cells);
    }
    else if (cloud_ && !cloud_->empty ())
      PCL_WARN ("[pcl::PointCloudOccupancySource::getCells] the cloud is unorganized and has no viewpoint "
                "(sensor origin 0, identity orientation, no setViewpoint()): unknown space cannot be told "
                "from free space, so everything without points counts as free\n");
  }
  return true;
}

template <typename PointT>
bool
pcl::PointCloudOccupancySource<PointT>::getCells (const Eigen::AlignedBox3f& region, float resolution,
                                                  bool include_unknown,
                                                  std::vector<OccupancyCell>& cells) const
{
  std::vector<grasp_envelope::detail::FlaggedCell> flagged;
  if (!getFlaggedCells (region, resolution, include_unknown, flagged))
    return false;
  for (const auto& c : flagged)
    cells.push_back ({c.index, grasp_envelope::detail::labelOfFlags (c.flags)});
  return true;
}

template <typename PointT>
pcl::CellLabel
pcl::PointCloudOccupancySource<PointT>::labelAt (const Eigen::Vector3f& point_map, float resolution) const
{
  if (!point_map.allFinite () || !(resolution > 0.f))
    return CellLabel::FREE;
  const Eigen::Vector3i index = (point_map / resolution).array ().floor ().template cast<int> ();
  const Eigen::Vector3f centre = (index.cast<float> ().array () + 0.5f) * resolution;
  const Eigen::AlignedBox3f box (centre.array () - 0.25f * resolution, centre.array () + 0.25f * resolution);
  std::vector<grasp_envelope::detail::FlaggedCell> cells;
  if (!getFlaggedCells (box, resolution, cells))
    return CellLabel::FREE;
  for (const auto& c : cells)
    if (c.index == index)
      return grasp_envelope::detail::labelOfFlags (c.flags);
  grasp_envelope::detail::ViewRangeMap fresh;
  const grasp_envelope::detail::ViewRangeMap* v = view (resolution, fresh);
  if (v && v->behind (centre, resolution) != 0)
    return CellLabel::UNKNOWN;
  return CellLabel::FREE;
}

template <typename PointT>
bool
pcl::PointCloudOccupancySource<PointT>::getSubCells (const std::vector<OccupancyCell>& coarse,
                                                     float resolution, int subdivision, bool include_unknown,
                                                     std::vector<OccupancyCell>& fine,
                                                     std::vector<std::uint32_t>& begin) const
{
  if (subdivision <= 1 || coarse.empty ())
    return OccupancySource::getSubCells (coarse, resolution, subdivision, include_unknown, fine, begin);
  fine.clear ();
  begin.assign (1, 0);
  const float fine_res = resolution / static_cast<float> (subdivision);
  std::vector<grasp_envelope::detail::FlaggedCell> occupied;
  if (!voxelize (fine_res, occupied, "pcl::PointCloudOccupancySource::getSubCells", nullptr))
    return false;
  std::vector<std::pair<Eigen::Vector3i, std::uint8_t>> sorted;
  sorted.reserve (occupied.size ());
  for (const auto& c : occupied)
    sorted.emplace_back (c.index, c.flags);
  const auto less = [] (const auto& a, const auto& b)
  {
    return std::lexicographical_compare (a.first.data (), a.first.data () + 3, b.first.data (),
                                         b.first.data () + 3);
  };
  std::sort (sorted.begin (), sorted.end (), less);
  grasp_envelope::detail::ViewRangeMap fresh_view;
  const grasp_envelope::detail::ViewRangeMap* v = include_unknown ? view (resolution, fresh_view) : nullptr;
  const std::size_t all = static_cast<std::size_t> (subdivision) * subdivision * subdivision;
  std::vector<OccupancyCell> here;
  for (const OccupancyCell& c : coarse)
  {
    here.clear ();
    for (int k = 0; k < subdivision; ++k)
      for (int j = 0; j < subdivision; ++j)
        for (int i = 0; i < subdivision; ++i)
        {
          const Eigen::Vector3i f = c.index * subdivision + Eigen::Vector3i (i, j, k);
          const auto it
            = std::lower_bound (sorted.begin (), sorted.end (), std::make_pair (f, std::uint8_t (0)), less);
          if (it != sorted.end () && it->first == f)
            here.push_back ({f, grasp_envelope::detail::labelOfFlags (it->second)});
          // unknown as getCells() has it: more than a (coarse) cell beyond the nearest point
          else if (v && v->behind ((f.cast<float> ().array () + 0.5f) * fine_res, resolution) != 0)
            here.push_back ({f, CellLabel::UNKNOWN});
        }
    bool uniform = here.size () == all;
    for (std::size_t i = 0; uniform && i < here.size (); ++i)
      uniform = here[i].label == c.label;
    if (!uniform)
      fine.insert (fine.end (), here.begin (), here.end ());
    begin.push_back (static_cast<std::uint32_t> (fine.size ()));
  }
  return true;
}

template <typename PointT>
Eigen::AlignedBox3f
pcl::PointCloudOccupancySource<PointT>::bounds () const
{
  Eigen::AlignedBox3f b;
  if (cloud_)
    for (const auto& p : *cloud_)
      if (p.getVector3fMap ().allFinite ())
        b.extend (p.getVector3fMap ());
  return b;
}
