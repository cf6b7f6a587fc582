#pragma once

#include <pcl_grasp_envelope/common/camera_intrinsics.h>
#include <pcl_grasp_envelope/common/occupancy_source.h>
#include <pcl_grasp_envelope/common/primitive_shape.h>
#include <pcl_grasp_envelope/envelope/target_marking_occupancy_source.h>

#include <pcl/PointIndices.h>
#include <pcl/point_cloud.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace pcl
{

namespace grasp_envelope
{
namespace detail
{

/** \brief Bits of a voxelized point-cloud cell: which kinds of point fell into it. */
enum CellFlags : std::uint8_t
{
  CELL_TARGET = 1,   ///< a target point lies in the cell
  CELL_OBSTACLE = 2, ///< a non-target point lies in the cell
  CELL_UNKNOWN = 4   ///< never observed (not produced from points; used by the estimation)
};

/** \brief One occupied cell of a voxelized point set (map-aligned grid, see OccupancyCell). */
struct FlaggedCell
{
  Eigen::Vector3i index; ///< cell index in the map-aligned grid
  std::uint8_t flags;    ///< CellFlags bits
};

/** \brief Voxelizes \a points (map frame) into the map-aligned grid of size \a resolution
 * (metres): one cell per occupied voxel with the union of its points' flags (\a target[i] !=
 * 0 marks a target point; \a target may be empty = no target). Non-finite points and points
 * farther than about 10⁶ cells from the origin (the range of packCellKey()) are skipped and
 * counted in \a skipped (if given). */
void voxelizePoints (const std::vector<Eigen::Vector3f>& points, const std::vector<std::uint8_t>& target,
                     float resolution, std::vector<FlaggedCell>& cells, std::size_t* skipped = nullptr);

/** \brief Range image of a point set seen from a viewpoint: per angular bin (azimuth, elevation
 * in the sensor frame) the range of the nearest point and whether that point is a target point.
 * Bins are about half a cell wide at the median range of the points. */
class ViewRangeMap
{
public:
  /** \brief Builds the map of the finite \a points (map frame; \a target flags as
   * voxelizePoints()) seen from \a origin with \a orientation (sensor to map), for cells of
   * size \a resolution. */
  void build (const std::vector<Eigen::Vector3f>& points, const std::vector<std::uint8_t>& target,
              const Eigen::Vector3f& origin, const Eigen::Quaternionf& orientation, float resolution);

  /** \brief False until build() saw at least one finite point. */
  bool valid () const { return !range_.empty (); }

  /** \brief 0 when \a p (map frame) is not behind an observed surface (in front of it, or in a
   * direction without a point), 1 when it lies more than \a margin beyond the nearest point of
   * its direction, 2 when that nearest point is a target point. */
  int behind (const Eigen::Vector3f& p, float margin) const;

  /** \brief Resolution the map was built for (0 before build()). */
  float resolution () const { return resolution_; }

private:
  Eigen::Vector3f origin_ = Eigen::Vector3f::Zero ();
  Eigen::Matrix3f to_sensor_ = Eigen::Matrix3f::Identity ();
  float az0_ = 0.f, el0_ = 0.f, inv_bin_ = 0.f, resolution_ = 0.f;
  int width_ = 0, height_ = 0;
  std::vector<float> range_;
  std::vector<std::uint8_t> target_;
};

/** \brief Appends to \a cells the unknown cells of the map-aligned grid of size \a resolution
 * whose centres lie in \a region: cells without points (\a occupied, the occupied cells in the
 * region) that lie more than a cell beyond the nearest point of their direction in \a view. */
void appendUnknownCells (const ViewRangeMap& view, const Eigen::AlignedBox3f& region, float resolution,
                         const std::vector<FlaggedCell>& occupied, std::vector<FlaggedCell>& cells);

/** \brief The label a cell reports through OccupancySource (TARGET before OTHER_OBJECT). */
inline CellLabel
labelOfFlags (std::uint8_t flags)
{
  if (flags & CELL_TARGET)
    return CellLabel::TARGET;
  if (flags & CELL_OBSTACLE)
    return CellLabel::OTHER_OBJECT;
  return (flags & CELL_UNKNOWN) ? CellLabel::UNKNOWN : CellLabel::FREE;
}

/** \brief The CellFlags of a label (OTHER_OBJECT and BACKGROUND are obstacles; FREE: none). */
inline std::uint8_t
flagsOfLabel (CellLabel label)
{
  switch (label)
  {
  case CellLabel::TARGET:
    return CELL_TARGET;
  case CellLabel::OTHER_OBJECT:
  case CellLabel::BACKGROUND:
    return CELL_OBSTACLE;
  case CellLabel::UNKNOWN:
    return CELL_UNKNOWN;
  case CellLabel::FREE:
    break;
  }
  return 0;
}

} // namespace detail
} // namespace grasp_envelope

/** \brief Occupancy of a plain scene cloud (map frame, metres): a cell is occupied when a
 * finite point lies in it, CellLabel::TARGET when one of those points is a target point (by
 * indices or by label), otherwise CellLabel::OTHER_OBJECT.
 *
 * Unknown space (docs/architecture.md, "Unknown space") comes from the viewpoint: a cell
 * without points that lies, along the ray from the viewpoint, more than a cell beyond the
 * nearest point of its direction is CellLabel::UNKNOWN; cells in front of the observed surface
 * and in directions without points are free. The viewpoint is setViewpoint(), else the cloud's
 * sensor_origin_ / sensor_orientation_ when they are not the default (origin 0, identity), else
 * the origin for an organized cloud (a camera's image in its own frame). An unorganized cloud
 * with the default sensor pose has no viewpoint: asking it for unknown cells logs a PCL_WARN
 * and everything without points counts as free.
 *
 * Voxelization at a resolution is cached by prepare() (so a query is a filter of the cached
 * cells); queries at other resolutions voxelize on the fly. Const queries are thread-safe;
 * setters and prepare() are not.
 *
 * Precompiled for pcl::PointXYZ, pcl::PointXYZRGB, pcl::PointXYZRGBA, pcl::PointXYZRGBL and
 * pcl::PointXYZL (setTargetLabel() needs a type with a label field); other point types need
 * PCL_NO_PRECOMPILE.
 */
template <typename PointT> class PointCloudOccupancySource : public OccupancySource
{
public:
  using Ptr = std::shared_ptr<PointCloudOccupancySource<PointT>>;            ///< shared pointer
  using ConstPtr = std::shared_ptr<const PointCloudOccupancySource<PointT>>; ///< shared pointer to const
  using PointCloudConstPtr = typename pcl::PointCloud<PointT>::ConstPtr;     ///< shared scene cloud

  /** \brief The scene, map frame. NaN / Inf points are skipped. */
  void setInputCloud (const PointCloudConstPtr& cloud)
  {
    cloud_ = cloud;
    cache_.clear ();
    cache_resolution_ = 0.f;
  }

  /** \brief Indices (into the input cloud) of the target's points; replaces a target label. */
  void setTargetIndices (const std::vector<int>& indices)
  {
    target_indices_ = indices;
    use_label_ = false;
    has_target_ = true;
    cache_.clear ();
    cache_resolution_ = 0.f;
  }

  /** \brief Target points are those whose `label` field / \a divisor equals \a label (divisor 1:
   * the label itself; 10 for the mOSD scheme where label / 10 is the object id). Only for
   * point types with a label field (prepare() fails otherwise). */
  void setTargetLabel (std::uint32_t label, std::uint32_t divisor = 1)
  {
    target_label_ = label;
    label_divisor_ = divisor;
    use_label_ = true;
    has_target_ = true;
    cache_.clear ();
    cache_resolution_ = 0.f;
  }

  /** \brief The viewpoint of the cloud (sensor position and orientation, sensor to map), for
   * its unknown space; overrides the cloud's sensor_origin_ / sensor_orientation_. */
  void setViewpoint (const Eigen::Vector3f& origin,
                     const Eigen::Quaternionf& orientation = Eigen::Quaternionf::Identity ())
  {
    vp_origin_ = origin;
    vp_orientation_ = orientation;
    vp_set_ = true;
    cache_.clear ();
    cache_resolution_ = 0.f;
  }

  /** \brief Back to the viewpoint of the cloud itself (see the class description). */
  void clearViewpoint ()
  {
    vp_set_ = false;
    cache_.clear ();
    cache_resolution_ = 0.f;
  }

  /** \brief The viewpoint used for unknown space: false when there is none (an unorganized cloud
   * with the default sensor pose and no setViewpoint()).
   * \param[out] origin sensor position, map frame
   * \param[out] orientation sensor to map rotation */
  bool getViewpoint (Eigen::Vector3f& origin, Eigen::Quaternionf& orientation) const;

  /** \brief Voxelizes the cloud at \a resolution (metres) and caches the cells; false,
   * logged and in getLastError(), naming the problem (no cloud, resolution ≤ 0 or not finite,
   * target index out of range, target label on a point type without label, label divisor 0). */
  bool prepare (float resolution);

  /** \brief Why the last prepare() failed; empty after a success. (The const queries log their
   * failures but keep nothing, so that they stay safe to call concurrently.) */
  const std::string& getLastError () const { return last_error_; }

  /** \brief Number of cached occupied cells (after prepare()). */
  std::size_t getCachedCellCount () const { return cache_.size (); }

  /** \brief Cells (with target / obstacle flags) of the cloud at \a resolution (metres) whose
   * centres lie in \a region (map frame); false, logged, on an empty or non-finite region or
   * on bad input (as prepare()). */
  bool getFlaggedCells (const Eigen::AlignedBox3f& region, float resolution,
                        std::vector<grasp_envelope::detail::FlaggedCell>& cells) const
  {
    return getFlaggedCells (region, resolution, false, cells);
  }

  /** \brief As getFlaggedCells(), also listing the unknown cells (flag CELL_UNKNOWN) when
   * \a include_unknown is set and the cloud has a viewpoint (a PCL_WARN when it has none). */
  bool getFlaggedCells (const Eigen::AlignedBox3f& region, float resolution, bool include_unknown,
                        std::vector<grasp_envelope::detail::FlaggedCell>& cells) const;

  /** \brief Number of target points (after prepare()). */
  std::size_t getTargetPointCount () const { return target_point_count_; }

  /** \brief Centroid of the target points (map frame); false when there are none or the
   * target is invalid. */
  bool targetCentroid (Eigen::Vector3f& centroid) const;

  /** \copydoc OccupancySource::getCells
   * Unknown cells come from the viewpoint (see the class description). */
  bool getCells (const Eigen::AlignedBox3f& region, float resolution, bool include_unknown,
                 std::vector<OccupancyCell>& cells) const override;

  /** \copydoc OccupancySource::labelAt */
  CellLabel labelAt (const Eigen::Vector3f& point_map, float resolution) const override;

  /** \brief \copybrief OccupancySource::getSubCells
   * The fine cells holding points are found in one voxelization of the cloud at the fine size;
   * unknown fine cells as for getCells(), from the view of the coarse \a resolution. */
  bool getSubCells (const std::vector<OccupancyCell>& coarse, float resolution, int subdivision,
                    bool include_unknown, std::vector<OccupancyCell>& fine,
                    std::vector<std::uint32_t>& begin) const override;

  /** \brief Bounds of the finite points of the cloud (map frame). */
  Eigen::AlignedBox3f bounds () const override;

  /** \brief The finite target points inside \a region (map frame). */
  void getTargetSurfacePoints (const Eigen::AlignedBox3f& region,
                               std::vector<Eigen::Vector3f>& points) const override;

  /** \brief A cell is in the target's shadow when the nearest point in its direction from the
   * viewpoint is a target point and the cell lies more than a cell beyond it; none without a
   * viewpoint. */
  void getTargetShadow (const std::vector<Eigen::Vector3i>& cells, float resolution,
                        std::vector<std::uint8_t>& in_shadow) const override;

private:
  // The view of the cloud at \a resolution (cached by prepare(), else built into \a fresh);
  // nullptr without a viewpoint.
  const grasp_envelope::detail::ViewRangeMap* view (float resolution,
                                                    grasp_envelope::detail::ViewRangeMap& fresh) const;

  bool collect (std::vector<Eigen::Vector3f>& points, std::vector<std::uint8_t>& target,
                std::string& reason) const;

  // Logs a failure as \a caller; stores it in *error when given.
  bool voxelize (float resolution, std::vector<grasp_envelope::detail::FlaggedCell>& cells,
                 const char* caller, std::string* error) const;

  PointCloudConstPtr cloud_;
  std::vector<int> target_indices_;
  std::uint32_t target_label_ = 0;
  std::uint32_t label_divisor_ = 1;
  bool use_label_ = false;
  bool has_target_ = false;
  std::vector<grasp_envelope::detail::FlaggedCell> cache_;
  float cache_resolution_ = 0.f;
  std::size_t target_point_count_ = 0;
  std::string last_error_;
  bool vp_set_ = false;
  Eigen::Vector3f vp_origin_ = Eigen::Vector3f::Zero ();
  Eigen::Quaternionf vp_orientation_ = Eigen::Quaternionf::Identity ();
  grasp_envelope::detail::ViewRangeMap view_;  // at cache_resolution_ (when there is a viewpoint)
  std::vector<Eigen::Vector3f> target_points_; // finite target points, after prepare()
};

} // namespace pcl

#ifdef PCL_NO_PRECOMPILE
#include <pcl_grasp_envelope/envelope/impl/point_cloud_occupancy_source.hpp>
#endif
