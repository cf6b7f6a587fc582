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
 * (docs/architecture.md, "Collision rules"). */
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
  CellLabel label;       ///< never CellLabel::FREE
};

/** \brief Source of scene occupancy for the grasp envelope estimation.
 *
 * The open interface that TSDF volumes, multi-TSDF maps and plain point clouds implement;
 * GraspEnvelopeEstimation knows nothing else about the scene.
 * Implementations must be safe to query concurrently from several threads through a const
 * reference; for that reason a failed query logs its message (reportError()) but keeps no
 * last error, and the caller reports the failure to its own caller.
 */
class OccupancySource
{
public:
  using Ptr = std::shared_ptr<OccupancySource>;            ///< shared pointer
  using ConstPtr = std::shared_ptr<const OccupancySource>; ///< shared pointer to const

  virtual ~OccupancySource () = default;

  /** \brief Appends to \a cells every non-free cell of the map-aligned grid with cell size
   * \a resolution whose centre lies inside \a region.
   *
   * A cell is occupied when any observed surface lies in it; it is labelled with the
   * highest-priority label found there (TARGET > OTHER_OBJECT > BACKGROUND). Order is
   * unspecified; each cell appears once.
   * \param[in] region query box, map frame, metres
   * \param[in] resolution cell size, metres (the collision map's resolution)
   * \param[in] include_unknown also list never-observed cells, as CellLabel::UNKNOWN
   * \param[out] cells receives the cells (appended)
   * \return false (logged through reportError()) when resolution ≤ 0 or the region is
   * empty or not finite. */
  virtual bool getCells (const Eigen::AlignedBox3f& region, float resolution, bool include_unknown,
                         std::vector<OccupancyCell>& cells) const = 0;

  /** \brief Label of the grid cell of size \a resolution (metres) that contains
   * \a point_map (map frame, metres). */
  virtual CellLabel labelAt (const Eigen::Vector3f& point_map, float resolution) const = 0;

  /** \brief Axis-aligned bounds (map frame) of everything the source knows about; empty
   * when it holds nothing. */
  virtual Eigen::AlignedBox3f bounds () const = 0;

  /** \brief Appends to \a points the observed surface of the target inside \a region: the
   * measured points of the target, or samples of its fused surface (map frame, metres).
   *
   * The estimation certifies target contact with these points, not with cells: a posture
   * touches the target only when a closing finger sweeps one of them. A source that knows no
   * target (or none inside \a region) appends nothing. The default appends nothing;
   * GraspEnvelopeEstimation then certifies contact against the centres of the source's target
   * cells (within half a cell diagonal of the surface), so a source that can give points should.
   * \param[in] region query box, map frame, metres
   * \param[out] points receives the points (appended) */
  virtual void getTargetSurfacePoints (const Eigen::AlignedBox3f& region,
                                       std::vector<Eigen::Vector3f>& points) const
  {
    (void)region;
    (void)points;
  }

  /** \brief For each of \a cells (indices of unknown cells of the map-aligned grid with cell
   * size \a resolution), whether it lies in the target's own occlusion shadow: the views that
   * could have observed it saw the target's surface in front of it (docs/architecture.md,
   * "Unknown space").
   *
   * GraspEnvelopeEstimation counts such cells as target when they lie inside the target's
   * fitted solid (the fit stands for the hidden side); all other unknown cells stay unknown.
   * The default marks none (\a in_shadow all 0), the safe answer: unknown space stays unknown.
   * \param[in] cells unknown cells, as listed by getCells()
   * \param[in] resolution cell size, metres
   * \param[out] in_shadow one entry per cell (resized): 1 in the target's shadow, else 0 */
  virtual void getTargetShadow (const std::vector<Eigen::Vector3i>& cells, float resolution,
                                std::vector<std::uint8_t>& in_shadow) const
  {
    (void)resolution;
    in_shadow.assign (cells.size (), 0);
  }

  /** \brief What \a coarse cells (as getCells() listed them at \a resolution) hold at a grid
   * \a subdivision times finer, for the exact tests of the collision pass (docs/architecture.md,
   * "Collision rules").
   *
   * The fine grid nests in the coarse one: fine cell s·i + k, k ∈ [0, s)³, lies in coarse cell
   * i (s = \a subdivision). For coarse cell n, \a fine receives its non-free fine cells, as
   * getCells() at resolution / s would label them, at [\a begin[n], \a begin[n + 1]); a cell
   * whose s³ fine cells all carry its own label lists none (it is uniform, and its own box is
   * exact). A fine cell is never occupied or unknown inside a coarse cell that getCells() calls
   * free, so nothing the coarse query missed appears here.
   * The default asks getCells() once per coarse cell; sources that hold finer structure may
   * answer it faster.
   * \param[in] coarse the coarse cells
   * \param[in] resolution their size, metres
   * \param[in] subdivision s ≥ 1
   * \param[in] include_unknown also list unknown fine cells
   * \param[out] fine receives the fine cells (cleared first)
   * \param[out] begin receives coarse.size () + 1 offsets into \a fine
   * \return false (logged) when resolution ≤ 0, subdivision < 1 or a query fails */
  virtual bool getSubCells (const std::vector<OccupancyCell>& coarse, float resolution, int subdivision,
                            bool include_unknown, std::vector<OccupancyCell>& fine,
                            std::vector<std::uint32_t>& begin) const;
};

} // namespace pcl
