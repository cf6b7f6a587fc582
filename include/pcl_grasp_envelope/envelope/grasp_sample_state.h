#pragma once

#include <limits>

namespace pcl
{

/** \brief What the collision pass (paper Sec. III-C) learned about one sample of the grid S.
 *
 * Filled by GraspEnvelopeEstimation, one per sample in GraspEnvelopePrimitive linear-index
 * order, and consumed by GraspEnvelopeFitting (Sec. III-D). Openings in radians.
 * - a scene cell in the palm footprint sets palm_collision;
 * - a target cell under a finger swept at openings [a, b] raises q_min to b and sets
 *   target_contact;
 * - an obstacle cell under a finger swept at [a, b] lowers q_max to a.
 */
struct GraspSampleState
{
  float q_min = 0.f;           ///< smallest valid pre-grasp opening, rad (starts at 0)
  float q_max = 0.f;           ///< largest valid pre-grasp opening, rad (starts at q_open)
  bool palm_collision = false; ///< a scene cell lies in the palm footprint
  bool target_contact = false; ///< closing the fingers meets the target

  GraspSampleState () = default;

  /** \brief The state before any cell is seen: openings [0, \a q_open], no collision, no contact. */
  explicit GraspSampleState (float q_open) : q_max (q_open) {}

  /** \brief Back to the state before any cell is seen. */
  void reset (float q_open)
  {
    q_min = 0.f;
    q_max = q_open;
    palm_collision = false;
    target_contact = false;
  }

  /** \brief Valid (docs/architecture.md, "Collision rules"): no palm collision, target contact, and q_min <
   * q_max. */
  bool valid () const { return !palm_collision && target_contact && q_min < q_max; }
};

} // namespace pcl
