#pragma once

#include <limits>

namespace pcl
{

/** \brief What the collision pass (paper Sec. III-C) learned about one sample of the grid S.
 *
 * Filled by GraspEnvelopeEstimation, one per sample in GraspEnvelopePrimitive linear-index
 * order, and consumed by GraspEnvelopeFitting (Sec. III-D). Openings in radians.
 * - a scene cell in the palm footprint sets palm_collision;
 * - a target cell under a finger swept at openings [a, b] raises q_min to b;
 * - target_contact: a finger sweeps a point of the target's observed surface (exact test);
 * - an obstacle cell under a finger swept at [a, b] lowers q_max to a.
 *
 * The flags palm_unknown, fingers_unknown and outside_cone say why an otherwise good sample is
 * invalid (GraspEnvelopeDiagnosis counts them).
 */
struct GraspSampleState
{
  float q_min = 0.f;            ///< smallest valid pre-grasp opening, rad (starts at 0)
  float q_max = 0.f;            ///< largest valid pre-grasp opening, rad (starts at q_open)
  bool palm_collision = false;  ///< a scene cell lies in the palm footprint
  bool target_contact = false;  ///< closing the fingers meets the target's observed surface
  bool palm_unknown = false;    ///< the palm collides with unknown cells only (counted as occupied)
  bool fingers_unknown = false; ///< q_min ≥ q_max only because unknown cells limit q_max
  bool outside_cone = false;    ///< the approach axis lies outside the approach cone
  /** \brief With approach checking (GraspEnvelopeEstimation::setCheckApproach()): the straight
   * approach from the pre-grasp pose is blocked (the swept palm meets a cell, or the swept
   * fingers leave no opening); q_min, q_max then stay those of the final posture. */
  bool approach_blocked = false;
  bool approach_unknown = false; ///< approach_blocked only because of unknown cells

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
    palm_unknown = false;
    fingers_unknown = false;
    outside_cone = false;
    approach_blocked = false;
    approach_unknown = false;
  }

  /** \brief Valid (docs/architecture.md, "Collision rules"): no palm collision, target contact,
   * q_min < q_max, a free approach when approach checking is on, and inside the approach cone
   * when one is set. */
  bool valid () const
  {
    return !palm_collision && target_contact && !outside_cone && !approach_blocked && q_min < q_max;
  }
};

} // namespace pcl
