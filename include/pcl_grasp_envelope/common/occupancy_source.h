#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace pcl
{

/** \brief What a cell of the scene holds, as the grasp envelope estimation sees it
 * (docs/architecture.md, collision rules). */
enum class CellLabel : std::uint8_t
{
  FREE = 0,         ///< observed empty space
  UNKNOWN = 1,      ///< never observed
  BACKGROUND = 2,   ///< environment: support surfaces, shelf boards, walls
  OTHER_OBJECT = 3, ///< any object other than the target
  TARGET = 4        ///< the object to grasp
};

/** \brief Human-readable name of a label ("free", "unknown", "background", "other", "target"). */
const char* cellLabelName (CellLabel label);

/** \brief One non-free cell of a map-aligned grid.
 *
 * The grid with cell size `resolution` is aligned to the map origin: cell (i, j, k) covers
 * [i·res, (i+1)·res) × [j·res, (j+1)·res) × [k·res, (k+1)·res) in the map frame, so its
 * centre is ((i+½)·res, (j+½)·res, (k+½)·res).
 */
struct OccupancyCell
{
  Eigen::Vector3i index; ///< cell index in the map-aligned grid
  CellLabel label;       ///< never Free
};

/** \brief Source of scene occupancy for the grasp envelope estimation.
 *
 * The open interface that TSDF volumes, multi-TSDF maps and plain point clouds implement
 *; GraspEnvelopeEstimation knows nothing else.
 * Implementations must be safe to query concurrently from several threads through a const
 * reference.
 */
class OccupancySource
{
public:
  using Ptr = std::shared_ptr<OccupancySource>;
  using ConstPtr = std::shared_ptr<const OccupancySource>;

  virtual ~OccupancySource () = default;

  /** \brief Appends to \a cells every non-free cell (occupied, and Unknown when
   * \a include_unknown is true) of the map-aligned grid with cell size \a resolution
   * whose centre lies inside \a region (map frame, metres). A cell is occupied when any
   * observed surface lies in it; it is labelled with the highest-priority label found
   * there (Target > OtherObject > Background). Order is unspecified; each cell appears once.
   * \return false (with a PCL_ERROR naming the problem) when resolution ≤ 0 or the region
   * is empty or not finite. */
  virtual bool getCells (const Eigen::AlignedBox3f& region, float resolution, bool include_unknown,
                         std::vector<OccupancyCell>& cells) const = 0;

  /** \brief Label of the grid cell of size \a resolution that contains \a point_map. */
  virtual CellLabel labelAt (const Eigen::Vector3f& point_map, float resolution) const = 0;

  /** \brief Axis-aligned bounds (map frame) of everything the source knows about; empty
   * when it holds nothing. */
  virtual Eigen::AlignedBox3f bounds () const = 0;
};

} // namespace pcl
