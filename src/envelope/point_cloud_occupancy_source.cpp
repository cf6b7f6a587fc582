#include <pcl_grasp_envelope/common/cell_key.h>
#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/envelope/impl/point_cloud_occupancy_source.hpp>
#include <pcl_grasp_envelope/envelope/point_cloud_occupancy_source.h>

#include <pcl/point_types.h>

#include <tsl/robin_map.h>

#include <algorithm>
#include <cmath>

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

bool
pcl::TargetMarkingOccupancySource::isTargetCell (const Eigen::Vector3i& index, float resolution,
                                                 const std::vector<Eigen::Vector3i>& target_cells) const
{
  if (!target_region_.isEmpty ())
  {
    const Eigen::Vector3f centre = (index.cast<float> ().array () + 0.5f) * resolution;
    if (target_region_.contains (centre))
      return true;
  }
  return std::binary_search (
    target_cells.begin (), target_cells.end (), index,
    [] (const Eigen::Vector3i& a, const Eigen::Vector3i& b)
    { return std::lexicographical_compare (a.data (), a.data () + 3, b.data (), b.data () + 3); });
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
  std::vector<Eigen::Vector3i> target_cells;
  for (const auto& p : target_points_)
    if (p.allFinite ())
      target_cells.push_back ((p / resolution).array ().floor ().cast<int> ());
  auto less = [] (const Eigen::Vector3i& a, const Eigen::Vector3i& b)
  { return std::lexicographical_compare (a.data (), a.data () + 3, b.data (), b.data () + 3); };
  std::sort (target_cells.begin (), target_cells.end (), less);
  for (std::size_t i = first; i < cells.size (); ++i)
  {
    const CellLabel l = cells[i].label;
    if (l != CellLabel::UNKNOWN && l != CellLabel::FREE
        && isTargetCell (cells[i].index, resolution, target_cells))
      cells[i].label = CellLabel::TARGET;
  }
  return true;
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
