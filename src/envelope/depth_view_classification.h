#pragma once
// What DepthViewOccupancySource computes for a region (private to the envelope module): the
// measured points with their evidence and labels, the target bound, and the non-free cells at
// two resolutions.

#include <pcl_grasp_envelope/common/cell_key.h>
#include <pcl_grasp_envelope/envelope/depth_view_occupancy_source.h>

#include <tsl/robin_map.h>

#include <cstdint>
#include <vector>

namespace pcl
{

namespace grasp_envelope
{
namespace detail
{

/** A measured point of a view inside the region. */
struct MeasuredViewPoint
{
  Eigen::Vector3f p;        ///< map frame
  std::uint32_t view;       ///< index of the view
  std::uint32_t pixel;      ///< v · width + u in that view
  CellLabel label;          ///< TARGET, OTHER_OBJECT or BACKGROUND
  bool uncertain_target;    ///< labelled target by the target bound, not by its own label
  std::uint16_t hits = 1;   ///< views that measure it (its own view included)
  std::uint16_t misses = 0; ///< views that see clearly through it
  bool kept = true;         ///< still an obstacle (log-odds above 0)
};

/** Nearest-point queries on a point set through a uniform hash grid. */
class NearestPointGrid
{
public:
  NearestPointGrid () = default;
  NearestPointGrid (const std::vector<Eigen::Vector3f>& points, float cell);
  bool empty () const { return points_.empty (); }
  /** Distance to the nearest point, or +inf when none lies within \a radius. */
  float distance (const Eigen::Vector3f& p, float radius) const;

private:
  float cell_ = 1.f;
  std::vector<Eigen::Vector3f> points_;
  tsl::robin_map<std::uint64_t, std::vector<std::uint32_t>, CellKeyHash> grid_;
};

/** A coarse cell's label and its fine cells [fine_begin, fine_end) (empty: uniform). */
struct ClassifiedCell
{
  CellLabel label;
  std::uint32_t fine_begin = 0, fine_end = 0;
};

} // namespace detail
} // namespace grasp_envelope

struct DepthViewOccupancySource::Classification
{
  Eigen::AlignedBox3f region;
  float resolution = 0.f;
  int subdivision = 1;
  std::vector<grasp_envelope::detail::MeasuredViewPoint> points;
  /** Per view, per pixel: 0 no point of the region, 1 a target point, 2 another point. */
  std::vector<std::vector<std::uint8_t>> pixel_kind;
  float target_bound = 0.f;
  tsl::robin_map<std::uint64_t, grasp_envelope::detail::ClassifiedCell, grasp_envelope::CellKeyHash>
    coarse; // cell key → cell
  std::vector<OccupancyCell> fine;
  Statistics statistics;
};

namespace grasp_envelope
{
namespace detail
{

/** What a DepthViewOccupancySource classifies from. */
struct DepthViewInputs
{
  const std::vector<DepthView>& views;
  const DepthViewOccupancyParameters& parameters;
  std::uint32_t target_id;
  const std::vector<Eigen::Vector3f>& target_surface;
  const std::vector<LabelledSurface>& surfaces;
  bool has_support;
  Eigen::Vector4f support;
  float support_clearance;
  bool has_solid;
  PrimitiveShape solid_shape;
  Eigen::Isometry3f solid_pose;
  float solid_radius, solid_height;
};

/** Classifies \a region at \a resolution (fine cells \a subdivision times smaller). */
void classifyDepthViews (const DepthViewInputs& in, const Eigen::AlignedBox3f& region, float resolution,
                         int subdivision, DepthViewOccupancySource::Classification& out);

} // namespace detail
} // namespace grasp_envelope
} // namespace pcl
