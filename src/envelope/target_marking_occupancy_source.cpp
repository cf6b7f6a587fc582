#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/envelope/target_marking_occupancy_source.h>

#include <algorithm>
#include <cmath>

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

bool
pcl::TargetMarkingOccupancySource::getSubCells (const std::vector<OccupancyCell>& coarse, float resolution,
                                                int subdivision, bool include_unknown,
                                                std::vector<OccupancyCell>& fine,
                                                std::vector<std::uint32_t>& begin) const
{
  if (!base_)
    return grasp_envelope::reportError ("pcl::TargetMarkingOccupancySource::getSubCells",
                                        "no base occupancy source (the constructor was given none)");
  // The base judges uniformity against the labels given, which may be this source's TARGET:
  // a base cell that is uniformly something else then lists its fine cells for marking here.
  std::vector<OccupancyCell> base_fine;
  std::vector<std::uint32_t> base_begin;
  if (!base_->getSubCells (coarse, resolution, subdivision, include_unknown, base_fine, base_begin))
    return false;
  const float fine_res = resolution / static_cast<float> (subdivision);
  const std::vector<Eigen::Vector3i> target_cells = sortedCellsOf (target_points_, fine_res);
  const std::size_t all = static_cast<std::size_t> (subdivision) * subdivision * subdivision;
  fine.clear ();
  begin.assign (1, 0);
  for (std::size_t n = 0; n < coarse.size (); ++n)
  {
    const std::size_t first = fine.size ();
    for (std::uint32_t i = base_begin[n]; i < base_begin[n + 1]; ++i)
    {
      OccupancyCell c = base_fine[i];
      if (c.label != CellLabel::UNKNOWN && c.label != CellLabel::FREE
          && isTargetCell (c.index, fine_res, target_cells))
        c.label = CellLabel::TARGET;
      fine.push_back (c);
    }
    bool uniform = fine.size () - first == all;
    for (std::size_t i = first; uniform && i < fine.size (); ++i)
      uniform = fine[i].label == coarse[n].label;
    if (uniform)
      fine.resize (first);
    begin.push_back (static_cast<std::uint32_t> (fine.size ()));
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
