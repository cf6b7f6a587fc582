#include <pcl_grasp_envelope/common/cell_key.h>
#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/envelope/impl/point_cloud_occupancy_source.hpp>
#include <pcl_grasp_envelope/envelope/point_cloud_occupancy_source.h>

#include <pcl/point_types.h>

#include <tsl/robin_map.h>

#include <algorithm>
#include <cmath>
#include <limits>

void
pcl::grasp_envelope::detail::voxelizePoints (const std::vector<Eigen::Vector3f>& points,
                                             const std::vector<std::uint8_t>& target, float resolution,
                                             std::vector<FlaggedCell>& cells, std::size_t* skipped)
{
  cells.clear ();
  std::size_t skip = 0;
  tsl::robin_map<std::uint64_t, std::uint32_t, CellKeyHash> slot;
  slot.reserve (points.size () / 4 + 16);
  const float inv = 1.f / resolution;
  for (std::size_t n = 0; n < points.size (); ++n)
  {
    const Eigen::Vector3f& p = points[n];
    if (!p.allFinite ())
    {
      ++skip;
      continue;
    }
    const Eigen::Vector3f f = (p * inv).array ().floor ();
    // Beyond what packCellKey() holds (with one cell to spare): skipped, never wrapped.
    if ((f.array ().abs () >= static_cast<float> (kCellKeyRange - 1)).any ())
    {
      ++skip;
      continue;
    }
    const Eigen::Vector3i index = f.cast<int> ();
    const std::uint8_t flag = (!target.empty () && target[n]) ? CELL_TARGET : CELL_OBSTACLE;
    auto [it, inserted] = slot.try_emplace (packCellKey (index), static_cast<std::uint32_t> (cells.size ()));
    if (inserted)
      cells.push_back ({index, flag});
    else
      cells[it->second].flags |= flag;
  }
  if (skipped)
    *skipped = skip;
}

void
pcl::grasp_envelope::detail::ViewRangeMap::build (const std::vector<Eigen::Vector3f>& points,
                                                  const std::vector<std::uint8_t>& target,
                                                  const Eigen::Vector3f& origin,
                                                  const Eigen::Quaternionf& orientation, float resolution)
{
  *this = ViewRangeMap ();
  origin_ = origin;
  to_sensor_ = orientation.normalized ().toRotationMatrix ().transpose ();
  resolution_ = resolution;
  // Directions (azimuth about the sensor's y axis from z, elevation towards y) and ranges.
  struct Ray
  {
    float az, el, range;
    std::uint8_t target;
  };
  std::vector<Ray> rays;
  rays.reserve (points.size ());
  float az_lo = 1e9f, az_hi = -1e9f, el_lo = 1e9f, el_hi = -1e9f;
  for (std::size_t i = 0; i < points.size (); ++i)
  {
    if (!points[i].allFinite ())
      continue;
    const Eigen::Vector3f p = to_sensor_ * (points[i] - origin_);
    const float range = p.norm ();
    if (!(range > 1e-6f))
      continue;
    Ray r{std::atan2 (p.x (), p.z ()), std::atan2 (p.y (), std::hypot (p.x (), p.z ())), range,
          static_cast<std::uint8_t> ((i < target.size () && target[i]) ? 1 : 0)};
    az_lo = std::min (az_lo, r.az);
    az_hi = std::max (az_hi, r.az);
    el_lo = std::min (el_lo, r.el);
    el_hi = std::max (el_hi, r.el);
    rays.push_back (r);
  }
  if (rays.empty ())
    return;
  // Bins about half a cell wide at the median range, at most 4 M of them.
  std::vector<float> ranges (rays.size ());
  for (std::size_t i = 0; i < rays.size (); ++i)
    ranges[i] = rays[i].range;
  std::nth_element (ranges.begin (), ranges.begin () + ranges.size () / 2, ranges.end ());
  const float median = std::max (ranges[ranges.size () / 2], resolution);
  float bin = 0.5f * resolution / median;
  const float span_az = az_hi - az_lo + 2.f * bin, span_el = el_hi - el_lo + 2.f * bin;
  constexpr float kMaxBins = 4.f * 1024.f * 1024.f;
  if (span_az * span_el / (bin * bin) > kMaxBins)
    bin = std::sqrt (span_az * span_el / kMaxBins);
  inv_bin_ = 1.f / bin;
  az0_ = az_lo - bin;
  el0_ = el_lo - bin;
  width_ = static_cast<int> (std::ceil ((az_hi - az0_) * inv_bin_)) + 2;
  height_ = static_cast<int> (std::ceil ((el_hi - el0_) * inv_bin_)) + 2;
  range_.assign (static_cast<std::size_t> (width_) * height_, std::numeric_limits<float>::infinity ());
  target_.assign (range_.size (), 0);
  for (const Ray& r : rays)
  {
    const int u = static_cast<int> ((r.az - az0_) * inv_bin_);
    const int v = static_cast<int> ((r.el - el0_) * inv_bin_);
    if (u < 0 || v < 0 || u >= width_ || v >= height_)
      continue;
    const std::size_t at = static_cast<std::size_t> (v) * width_ + u;
    if (r.range < range_[at])
    {
      range_[at] = r.range;
      target_[at] = r.target;
    }
  }
}

int
pcl::grasp_envelope::detail::ViewRangeMap::behind (const Eigen::Vector3f& point, float margin) const
{
  if (range_.empty ())
    return 0;
  const Eigen::Vector3f p = to_sensor_ * (point - origin_);
  const float az = std::atan2 (p.x (), p.z ());
  const float el = std::atan2 (p.y (), std::hypot (p.x (), p.z ()));
  const float u = (az - az0_) * inv_bin_, v = (el - el0_) * inv_bin_;
  if (!(u >= 0.f && v >= 0.f && u < width_ && v < height_))
    return 0;
  const std::size_t at = static_cast<std::size_t> (v) * width_ + static_cast<std::size_t> (u);
  const float first = range_[at];
  if (!(p.norm () > first + margin))
    return 0;
  return target_[at] ? 2 : 1;
}

void
pcl::grasp_envelope::detail::appendUnknownCells (const ViewRangeMap& view, const Eigen::AlignedBox3f& region,
                                                 float resolution, const std::vector<FlaggedCell>& occupied,
                                                 std::vector<FlaggedCell>& cells)
{
  if (!view.valid () || region.isEmpty ())
    return;
  const float inv = 1.f / resolution;
  // Cells whose centres lie in the region: ceil(min / R − ½) … floor(max / R − ½).
  const Eigen::Vector3i lo
    = (region.min () * inv).array ().unaryExpr ([] (float x) { return std::ceil (x - 0.5f); }).cast<int> ();
  const Eigen::Vector3i hi
    = (region.max () * inv).array ().unaryExpr ([] (float x) { return std::floor (x - 0.5f); }).cast<int> ();
  if ((hi.array () < lo.array ()).any ())
    return;
  const Eigen::Vector3i n = hi - lo + Eigen::Vector3i::Ones ();
  const std::size_t total = static_cast<std::size_t> (n[0]) * n[1] * n[2];
  if (total > (std::size_t{1} << 28))
    return; // a region this large is no grasp query; nothing sensible to enumerate
  std::vector<std::uint8_t> taken (total, 0);
  for (const auto& c : occupied)
  {
    const Eigen::Vector3i d = c.index - lo;
    if ((d.array () >= 0).all () && (d.array () < n.array ()).all ())
      taken[(static_cast<std::size_t> (d[2]) * n[1] + d[1]) * n[0] + d[0]] = 1;
  }
  std::size_t at = 0;
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i, ++at)
      {
        if (taken[at])
          continue;
        const Eigen::Vector3i index (lo[0] + i, lo[1] + j, lo[2] + k);
        const Eigen::Vector3f centre = (index.cast<float> ().array () + 0.5f) * resolution;
        if (view.behind (centre, resolution) != 0)
          cells.push_back ({index, CELL_UNKNOWN});
      }
}

void
pcl::TargetMarkingOccupancySource::getTargetSurfacePoints (const Eigen::AlignedBox3f& region,
                                                           std::vector<Eigen::Vector3f>& points) const
{
  if (target_points_.empty ())
  {
    if (base_)
      base_->getTargetSurfacePoints (region, points);
    return;
  }
  for (const auto& p : target_points_)
    if (p.allFinite () && region.contains (p))
      points.push_back (p);
}

void
pcl::TargetMarkingOccupancySource::setTargetSolid (PrimitiveShape shape, const Eigen::Isometry3f& pose,
                                                   float radius, float height, float margin,
                                                   const Eigen::Vector3f& up, float support_clearance)
{
  has_solid_ = std::isfinite (radius) && radius > 0.f && up.allFinite () && up.norm () > 0.f
               && pose.matrix ().allFinite ();
  if (!has_solid_)
    return;
  solid_shape_ = shape;
  solid_to_map_ = pose;
  solid_radius_ = radius + std::max (margin, 0.f);
  solid_half_height_ = (shape == PrimitiveShape::SPHERE ? radius : 0.5f * height) + std::max (margin, 0.f);
  solid_up_ = up.normalized ();
  // Lowest point of the (ungrown) solid along up.
  const Eigen::Vector3f axis = pose.linear ().col (2);
  const float c = std::min (1.f, std::abs (axis.dot (solid_up_)));
  const float reach = shape == PrimitiveShape::SPHERE
                        ? radius
                        : 0.5f * height * c + radius * std::sqrt (std::max (0.f, 1.f - c * c));
  solid_floor_ = solid_up_.dot (pose.translation ()) - reach + std::max (support_clearance, 0.f);
}

namespace
{

// Lexicographic order of cell indices, for sorted cell lists.
bool
cellLess (const Eigen::Vector3i& a, const Eigen::Vector3i& b)
{
  return std::lexicographical_compare (a.data (), a.data () + 3, b.data (), b.data () + 3);
}

// The cells of size \a resolution holding the finite \a points, sorted by cellLess().
std::vector<Eigen::Vector3i>
sortedCellsOf (const std::vector<Eigen::Vector3f>& points, float resolution)
{
  std::vector<Eigen::Vector3i> cells;
  for (const auto& p : points)
    if (p.allFinite ())
      cells.push_back ((p / resolution).array ().floor ().cast<int> ());
  std::sort (cells.begin (), cells.end (), cellLess);
  return cells;
}

} // namespace

bool
pcl::TargetMarkingOccupancySource::isTargetCell (const Eigen::Vector3i& index, float resolution,
                                                 const std::vector<Eigen::Vector3i>& target_cells) const
{
  if (!target_region_.isEmpty () || has_solid_)
  {
    const Eigen::Vector3f centre = (index.cast<float> ().array () + 0.5f) * resolution;
    if (!target_region_.isEmpty () && target_region_.contains (centre))
      return true;
    if (has_solid_ && solid_up_.dot (centre) >= solid_floor_)
    {
      const Eigen::Vector3f l = solid_to_map_.inverse () * centre;
      if (solid_shape_ == PrimitiveShape::SPHERE
            ? l.norm () <= solid_radius_
            : l.head<2> ().norm () <= solid_radius_ && std::abs (l.z ()) <= solid_half_height_)
        return true;
    }
  }
  return std::binary_search (target_cells.begin (), target_cells.end (), index, cellLess);
}

bool
pcl::TargetMarkingOccupancySource::getCells (const Eigen::AlignedBox3f& region, float resolution,
                                             bool include_unknown, std::vector<OccupancyCell>& cells) const
{
  if (!base_)
    return grasp_envelope::reportError ("pcl::TargetMarkingOccupancySource::getCells",
                                        "no base occupancy source (the constructor was given none)");
  const std::size_t first = cells.size ();
  if (!base_->getCells (region, resolution, include_unknown, cells))
    return false;
  const std::vector<Eigen::Vector3i> target_cells = sortedCellsOf (target_points_, resolution);
  for (std::size_t i = first; i < cells.size (); ++i)
  {
    const CellLabel l = cells[i].label;
    if (l != CellLabel::UNKNOWN && l != CellLabel::FREE
        && isTargetCell (cells[i].index, resolution, target_cells))
      cells[i].label = CellLabel::TARGET;
  }
  return true;
}

void
pcl::TargetMarkingOccupancySource::setObservingViews (const std::vector<ObservingView>& views)
{
  views_.clear ();
  for (const auto& v : views)
    if (v.intrinsics.isValid () && v.camera_to_map.matrix ().allFinite ())
      views_.push_back (v);
}

void
pcl::TargetMarkingOccupancySource::getTargetShadow (const std::vector<Eigen::Vector3i>& cells,
                                                    float resolution,
                                                    std::vector<std::uint8_t>& in_shadow) const
{
  if (views_.empty () || !base_)
  {
    if (base_)
      base_->getTargetShadow (cells, resolution, in_shadow);
    else
      in_shadow.assign (cells.size (), 0);
    return;
  }
  in_shadow.assign (cells.size (), 0);
  if (!std::isfinite (resolution) || !(resolution > 0.f) || cells.empty ())
    return;
  const std::vector<Eigen::Vector3i> target_cells = sortedCellsOf (target_points_, resolution);
  // How far a line of sight may run through the target before its near surface: the solid's
  // extent, else (no solid) the target points' bounding box diagonal.
  float extent = 0.f;
  if (has_solid_)
    extent = 2.f * solid_radius_ + (solid_shape_ == PrimitiveShape::SPHERE ? 0.f : 2.f * solid_half_height_);
  else if (!target_points_.empty ())
  {
    Eigen::AlignedBox3f box;
    for (const auto& p : target_points_)
      if (p.allFinite ())
        box.extend (p);
    extent = box.isEmpty () ? 0.f : box.diagonal ().norm ();
  }
  const float walk = extent + 2.f * resolution;
  const float step = 0.5f * resolution;
  std::vector<Eigen::Isometry3f> map_to_camera;
  for (const auto& v : views_)
    map_to_camera.push_back (v.camera_to_map.inverse ());
  for (std::size_t i = 0; i < cells.size (); ++i)
  {
    const Eigen::Vector3f centre = (cells[i].cast<float> ().array () + 0.5f) * resolution;
    bool seen_by_some = false, shadowed = true;
    for (std::size_t n = 0; n < views_.size () && shadowed; ++n)
    {
      const Eigen::Vector3f c = map_to_camera[n] * centre;
      float u = 0.f, v = 0.f;
      const CameraIntrinsics& K = views_[n].intrinsics;
      if (!K.project (c, u, v) || u < -0.5f || v < -0.5f || u > K.width - 0.5f || v > K.height - 0.5f)
        continue; // this view could not have seen the cell
      seen_by_some = true;
      const Eigen::Vector3f eye = views_[n].camera_to_map.translation ();
      const float length = std::min ((eye - centre).norm (), walk);
      const Eigen::Vector3f dir = (eye - centre).normalized ();
      bool met_target = false;
      Eigen::Vector3i last = cells[i];
      for (float t = step; t <= length; t += step)
      {
        const Eigen::Vector3f p = centre + t * dir;
        const Eigen::Vector3i index = (p / resolution).array ().floor ().cast<int> ();
        if (index == last)
          continue;
        last = index;
        const CellLabel l = base_->labelAt (p, resolution);
        if (l == CellLabel::FREE || l == CellLabel::UNKNOWN)
          continue;
        met_target = l == CellLabel::TARGET || isTargetCell (index, resolution, target_cells);
        break;
      }
      shadowed = met_target;
    }
    in_shadow[i] = seen_by_some && shadowed ? 1 : 0;
  }
}

pcl::CellLabel
pcl::TargetMarkingOccupancySource::labelAt (const Eigen::Vector3f& point_map, float resolution) const
{
  if (!base_)
    return CellLabel::FREE;
  const CellLabel l = base_->labelAt (point_map, resolution);
  if (l == CellLabel::UNKNOWN || l == CellLabel::FREE || !point_map.allFinite () || !(resolution > 0.f))
    return l;
  const Eigen::Vector3i index = (point_map / resolution).array ().floor ().cast<int> ();
  std::vector<Eigen::Vector3i> target_cells;
  for (const auto& p : target_points_)
    if (p.allFinite ())
    {
      const Eigen::Vector3i t = (p / resolution).array ().floor ().cast<int> ();
      if (t == index)
        return CellLabel::TARGET;
    }
  return isTargetCell (index, resolution, target_cells) ? CellLabel::TARGET : l;
}

#define PCL_GE_INSTANTIATE_PC_OCCUPANCY(T) template class pcl::PointCloudOccupancySource<T>;
PCL_GE_INSTANTIATE_PC_OCCUPANCY (pcl::PointXYZ)
PCL_GE_INSTANTIATE_PC_OCCUPANCY (pcl::PointXYZRGB)
PCL_GE_INSTANTIATE_PC_OCCUPANCY (pcl::PointXYZRGBA)
PCL_GE_INSTANTIATE_PC_OCCUPANCY (pcl::PointXYZRGBL)
PCL_GE_INSTANTIATE_PC_OCCUPANCY (pcl::PointXYZL)
