#pragma once

#include <pcl_grasp_envelope/common/camera_intrinsics.h>
#include <pcl_grasp_envelope/common/occupancy_source.h>
#include <pcl_grasp_envelope/common/primitive_shape.h>

#include <memory>
#include <vector>

namespace pcl
{

/** \brief Decorator that marks as CellLabel::TARGET the occupied cells of another source that
 * hold a given target point set or whose centres lie in a target box (map frame). Use it with
 * a plain TSDF, which reports every occupied cell as CellLabel::BACKGROUND. Unknown and free
 * cells are left as they are. Const queries are thread-safe when the base source's are.
 */
class TargetMarkingOccupancySource : public OccupancySource
{
public:
  using Ptr = std::shared_ptr<TargetMarkingOccupancySource>;            ///< shared pointer
  using ConstPtr = std::shared_ptr<const TargetMarkingOccupancySource>; ///< shared pointer to const

  /** \brief Marks the cells of \a base (kept by shared pointer). */
  explicit TargetMarkingOccupancySource (const OccupancySource::ConstPtr& base) : base_ (base) {}

  /** \brief Cells holding any of these points (map frame; non-finite ones are ignored) become
   * CellLabel::TARGET. */
  void setTargetPoints (const std::vector<Eigen::Vector3f>& points) { target_points_ = points; }

  /** \brief Cells whose centres lie in \a box (map frame) become CellLabel::TARGET. */
  void setTargetRegion (const Eigen::AlignedBox3f& box) { target_region_ = box; }

  /** \brief Occupied cells whose centres lie inside the target's fitted solid grown by
   * \a margin become CellLabel::TARGET, except within \a support_clearance of the solid's
   * lowest point along \a up (where the support it stands on lies). Use it when the target's
   * points cover only part of its surface (a segment's points miss its rim, handle or noisy
   * border, and the cells they miss would otherwise be obstacles on the target itself): no
   * other object can lie inside the target.
   * \param[in] shape cylinder (z of \a pose the axis, \a height along it) or sphere
   * \param[in] pose primitive to map (origin at the solid's centre)
   * \param[in] radius metres
   * \param[in] height cylinder height, metres (ignored for the sphere)
   * \param[in] margin growth of the solid, metres (e.g. half a cell)
   * \param[in] up the map's up direction (normalized here)
   * \param[in] support_clearance metres (e.g. one cell) */
  void setTargetSolid (PrimitiveShape shape, const Eigen::Isometry3f& pose, float radius, float height,
                       float margin, const Eigen::Vector3f& up, float support_clearance);

  /** \copydoc OccupancySource::getCells
   * Also fails, logged, when there is no base source. */
  bool getCells (const Eigen::AlignedBox3f& region, float resolution, bool include_unknown,
                 std::vector<OccupancyCell>& cells) const override;

  /** \brief The base source's fine cells, marked as getCells() marks cells: those holding a
   * target point or inside the target's solid become CellLabel::TARGET. */
  bool getSubCells (const std::vector<OccupancyCell>& coarse, float resolution, int subdivision,
                    bool include_unknown, std::vector<OccupancyCell>& fine,
                    std::vector<std::uint32_t>& begin) const override;

  /** \copydoc OccupancySource::labelAt */
  CellLabel labelAt (const Eigen::Vector3f& point_map, float resolution) const override;

  /** \brief The base source's bounds. */
  Eigen::AlignedBox3f bounds () const override { return base_ ? base_->bounds () : Eigen::AlignedBox3f (); }

  /** \brief The target points of setTargetPoints() inside \a region, else (none set) the base's. */
  void getTargetSurfacePoints (const Eigen::AlignedBox3f& region,
                               std::vector<Eigen::Vector3f>& points) const override;

  /** \brief One camera view that was fused into the base source. */
  struct ObservingView
  {
    Eigen::Isometry3f camera_to_map = Eigen::Isometry3f::Identity (); ///< optical frame to map
    CameraIntrinsics intrinsics; ///< its image size bounds what it could see
  };

  /** \brief The views fused into the base source, for getTargetShadow(). Views with invalid
   * intrinsics or a non-finite pose are ignored. */
  void setObservingViews (const std::vector<ObservingView>& views);

  /** \brief Without observing views, the base source's answer. With them, a cell is in the
   * target's shadow when at least one view could have seen it (its centre projects into that
   * view's image, in front of the camera) and every such view's line of sight, walked from the
   * cell towards the camera for at most the target solid's extent (diameter plus height, plus
   * two cells), meets a target cell (as getCells() labels them) before any
   * other occupied cell. A line that meets nothing occupied, or another object or the
   * background first, leaves the cell unknown. */
  void getTargetShadow (const std::vector<Eigen::Vector3i>& cells, float resolution,
                        std::vector<std::uint8_t>& in_shadow) const override;

private:
  bool isTargetCell (const Eigen::Vector3i& index, float resolution,
                     const std::vector<Eigen::Vector3i>& target_cells) const;

  OccupancySource::ConstPtr base_;
  std::vector<Eigen::Vector3f> target_points_;
  Eigen::AlignedBox3f target_region_; // empty by default
  bool has_solid_ = false;
  PrimitiveShape solid_shape_ = PrimitiveShape::CYLINDER;
  Eigen::Isometry3f solid_to_map_ = Eigen::Isometry3f::Identity ();
  float solid_radius_ = 0.f, solid_half_height_ = 0.f; // grown by the margin
  Eigen::Vector3f solid_up_ = Eigen::Vector3f::UnitZ ();
  float solid_floor_ = 0.f; // lowest height (along up) a marked cell centre may have
  std::vector<ObservingView> views_;
};

} // namespace pcl
