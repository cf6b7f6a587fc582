#pragma once

#include <Eigen/Geometry>

#include <cstddef>
#include <string>
#include <vector>

namespace pcl
{

/** \brief Why samples of the grid S are not valid, rule by rule, and where the unknown space
 * that blocks them lies (docs/architecture.md, "No-envelope diagnosis").
 *
 * Every sample is counted once, under the first rule that removes it, in this order:
 * no target contact, palm in occupied cells, palm in unknown cells, fingers blocked before the
 * target, approach blocked (with approach checking), outside the approach cone; the rest are
 * valid. Contact is certified exactly for the
 * samples that would be valid with unknown space free; for the others (already removed by an
 * occupied cell) the count uses the cells' grown contact. The blocking unknown cells are the
 * unknown cells that remove a sample which would be valid if unknown space were free (it has
 * target contact and is blocked only by unknown cells); they are where a next view would help.
 * Filled by GraspEnvelopeEstimation::compute() (getDiagnosis()) and written to the envelope
 * JSON (GraspEnvelopeSet::diagnosis, "diagnosis").
 */
struct GraspEnvelopeDiagnosis
{
  bool available = false;            ///< filled by a compute() (false: nothing known)
  std::size_t samples = 0;           ///< samples of the grid S
  std::size_t no_target_contact = 0; ///< no closing finger meets the target's observed surface
  std::size_t palm_occupied = 0;     ///< the palm holds an occupied (target or other) cell
  std::size_t palm_unknown = 0;      ///< the palm holds unknown cells (counted as occupied) only
  std::size_t fingers_blocked = 0;   ///< the fingers meet an obstacle before the target: q_min ≥ q_max
  std::size_t fingers_blocked_by_unknown = 0;  ///< of fingers_blocked: only because of unknown cells
  std::size_t approach_blocked = 0;            ///< the straight approach is blocked (approach checking only)
  std::size_t approach_blocked_by_unknown = 0; ///< of approach_blocked: only because of unknown cells
  bool approach_checked = false;               ///< approach checking was on
  std::size_t outside_cone = 0;                ///< valid but for the approach cone
  std::size_t valid = 0;                       ///< valid samples (inside the cone)
  bool palm_unknown_occupied = true;           ///< the unknown-space rule of the palm that was used
  bool fingers_unknown_occupied = true;        ///< the unknown-space rule of the fingers that was used
  float contact_inset = 0.f;                   ///< the contact inset that was used, metres
  std::size_t unknown_cells = 0;               ///< unknown cells in the primitive's reach (as queried)
  std::size_t blocking_unknown_cells = 0;      ///< unknown cells that block an otherwise valid sample
  Eigen::AlignedBox3f blocking_unknown_bounds; ///< bounds of their centres, map frame (empty when none)
  Eigen::Vector3f blocking_unknown_centroid = Eigen::Vector3f::Zero (); ///< mean of their centres, map frame
  /** \brief Centres (map frame) of at most kMaxListedCells blocking cells: an even subsample
   * (every k-th in scene order) when there are more. */
  std::vector<Eigen::Vector3f> blocking_unknown_centres;

  /** \brief Cap of blocking_unknown_centres. */
  static constexpr std::size_t kMaxListedCells = 64;

  /** \brief Name of the rule that removed the most samples ("no_target_contact",
   * "palm_occupied", "palm_unknown", "fingers_blocked", "approach_blocked", "outside_cone"); empty when none
   * removed any or nothing is available. */
  std::string dominantRule () const;

  /** \brief One line for a user: the per-rule counts and the blocking unknown cells. */
  std::string summary () const;
};

} // namespace pcl
