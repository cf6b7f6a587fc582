#pragma once

#include <pcl_grasp_envelope/envelope/grasp_envelope.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_primitive.h>
#include <pcl_grasp_envelope/envelope/grasp_sample_state.h>

#include <memory>
#include <string>
#include <vector>

namespace pcl
{

/** \brief Fits the top-N grasp envelopes to the sample states of a collision pass (paper
 * Sec. III-D): maximum-volume boxes of valid samples (MaxVolumeBox, wrap on the angular
 * axis) turned into GraspEnvelope objects.
 *
 * Opening bounds. An envelope promises one interval [q_min, q_max] for all its members, so
 * it is the intersection of the members' intervals. Boxes are searched on the valid samples
 * (as the paper); when the members of the best box share no opening (the intersection is
 * empty), the box is shrunk to its largest sub-box whose members share one: for each
 * candidate opening q* (midpoints between consecutive distinct interval ends of the box's
 * members, tried in order of decreasing member count and pruned once the count cannot beat
 * the best sub-box), the maximum box of members valid at q* is found; the largest wins
 * (ties by IndexBox::rankedBefore in the box's own coordinates). This is exact within the
 * box (grasp_envelope::reference::shrinkToCommonOpeningExhaustive checks it). Cells cut away
 * by the shrinking stay available to the next ranks; cells of accepted envelopes do not (the
 * envelopes are disjoint). Ranks are in the order found; each next envelope is the best of the
 * remaining valid samples, so qualities are non-increasing unless a box had to be shrunk.
 *
 * Usage:
 * \code
 * pcl::GraspEnvelopeFitting fitting;
 * fitting.setPrimitive (primitive);       // grid and pose in the map frame
 * fitting.setSampleStates (states);       // one GraspSampleState per sample
 * fitting.setMaxEnvelopes (5);
 * std::vector<pcl::GraspEnvelope> envelopes;
 * if (!fitting.compute (envelopes))       // false only for bad input
 *   std::cerr << fitting.getLastError ();
 * else if (envelopes.size () < 5)         // fewer than asked: not an error
 *   std::cout << fitting.getShortfallReason ();
 * \endcode
 */
class GraspEnvelopeFitting
{
public:
  using Ptr = std::shared_ptr<GraspEnvelopeFitting>;            ///< shared pointer
  using ConstPtr = std::shared_ptr<const GraspEnvelopeFitting>; ///< shared pointer to const

  /** \brief A fitting without primitive or states; at most 1 envelope. */
  GraspEnvelopeFitting () = default;

  /** \brief The primitive (grid and pose in the map frame) the states belong to. */
  void setPrimitive (const GraspEnvelopePrimitive& primitive) { primitive_ = primitive; }

  /** \brief The primitive the states belong to. */
  const GraspEnvelopePrimitive& getPrimitive () const { return primitive_; }

  /** \brief One state per sample of the primitive, in linear-index order (copied). */
  void setSampleStates (const std::vector<GraspSampleState>& states)
  {
    states_ = states;
    shared_states_.reset ();
  }

  /** \brief Sample states by shared pointer (not copied). */
  void setSampleStates (const std::shared_ptr<const std::vector<GraspSampleState>>& states)
  {
    shared_states_ = states;
    states_.clear ();
  }

  /** \brief At most this many envelopes (default 1). */
  void setMaxEnvelopes (std::size_t n) { max_envelopes_ = n; }

  /** \brief The largest number of envelopes compute() returns. */
  std::size_t getMaxEnvelopes () const { return max_envelopes_; }

  /** \brief Envelopes ranked 0, 1, …, disjoint; fewer than asked (none when no sample is
   * valid) with getShortfallReason() saying why.
   * \return false, logged and in getLastError() (\a envelopes empty), when the states do not
   * match the primitive */
  bool compute (std::vector<GraspEnvelope>& envelopes);

  /** \brief The largest sub-box of \a box (whose cells must all be valid) whose members share
   * an opening interval, exact, ties by IndexBox::rankedBefore in the box's own coordinates
   * (see the class description). Returns \a box itself when its members already share one.
   * Throws pcl::BadArgumentException when \a states does not match \a primitive. */
  static IndexBox shrinkToCommonOpening (const GraspEnvelopePrimitive& primitive,
                                         const std::vector<GraspSampleState>& states, const IndexBox& box);

  /** \brief What went wrong in the last failed compute(); empty after a success. */
  const std::string& getLastError () const { return last_error_; }

  /** \brief Why the last successful compute() returned fewer envelopes than
   * setMaxEnvelopes() asked for: no valid sample (with the counts per cause: palm collision,
   * no target contact, q_min ≥ q_max), the valid samples ran out after n envelopes, or none
   * was requested. Empty when it returned as many as asked, or when it failed. Part of the
   * result, not an error. */
  const std::string& getShortfallReason () const { return shortfall_reason_; }

  /** \brief Number of valid samples in the last compute(). */
  std::size_t getValidCount () const { return valid_count_; }

private:
  GraspEnvelopePrimitive primitive_;
  std::vector<GraspSampleState> states_;
  std::shared_ptr<const std::vector<GraspSampleState>> shared_states_;
  std::size_t max_envelopes_ = 1;
  std::string last_error_;
  std::string shortfall_reason_;
  std::size_t valid_count_ = 0;
};

namespace grasp_envelope
{
namespace reference
{

/** \brief Exhaustive GraspEnvelopeFitting::shrinkToCommonOpening: every sub-box of \a box is
 * enumerated and its members' opening intervals intersected. For tests and --verify. */
IndexBox shrinkToCommonOpeningExhaustive (const GraspEnvelopePrimitive& primitive,
                                          const std::vector<GraspSampleState>& states, const IndexBox& box);

} // namespace reference
} // namespace grasp_envelope

} // namespace pcl
