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

#define PCL_GE_INSTANTIATE_PC_OCCUPANCY(T) template class pcl::PointCloudOccupancySource<T>;
PCL_GE_INSTANTIATE_PC_OCCUPANCY (pcl::PointXYZ)
PCL_GE_INSTANTIATE_PC_OCCUPANCY (pcl::PointXYZRGB)
PCL_GE_INSTANTIATE_PC_OCCUPANCY (pcl::PointXYZRGBA)
PCL_GE_INSTANTIATE_PC_OCCUPANCY (pcl::PointXYZRGBL)
PCL_GE_INSTANTIATE_PC_OCCUPANCY (pcl::PointXYZL)
