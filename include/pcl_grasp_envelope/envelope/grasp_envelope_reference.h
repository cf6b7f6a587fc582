#pragma once

#include <pcl_grasp_envelope/envelope/grasp_envelope.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_primitive.h>
#include <pcl_grasp_envelope/envelope/grasp_sample_state.h>
#include <pcl_grasp_envelope/envelope/gripper_model.h>

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace pcl
{
namespace grasp_envelope
{
namespace reference
{

/** \brief Exact per-sample check of the gripper solids against scene points, independent of
 * the collision map (the reference of GraspEnvelopeEstimation's collision pass,
 * docs/architecture.md, "Collision rules").
 *
 * For every sample of \a primitive (posed in the map frame) and every finite point (map
 * frame): a point inside the palm box sets palm_collision; a target point (\a is_target[i]
 * != 0) that a finger box covers at openings with hull [a, b] raises q_min to b, and sets
 * target_contact when the finger box grown by \a contact_margin covers it at some opening;
 * any other point covered at [a, b] lowers q_max to a. Exact geometry (circle–rectangle
 * intersection in the finger plane). With \a contact_margin = −(the estimation's contact inset,
 * GraspEnvelopeEstimation::setContactInset()) this is the estimation's rule (contact certified
 * exactly against the target's surface points, the finger box shrunk): every sample the map-based
 * pass marks valid is valid here and its [q_min, q_max] lies inside this one (the map is
 * conservative for the palm and the opening bounds). A positive margin grants contact within it
 * (a weaker reference, for sources whose target is known only as cells).
 */
void sampleStatesExhaustive (const GraspEnvelopePrimitive& primitive, const GripperModel& gripper,
                             const std::vector<Eigen::Vector3f>& points,
                             const std::vector<std::uint8_t>& is_target, float contact_margin,
                             std::vector<GraspSampleState>& states);

/** \brief Comparison of a fast pass against the reference. */
struct SampleStateComparison
{
  std::size_t samples = 0;          ///< samples compared
  std::size_t fast_valid = 0;       ///< valid in the fast pass
  std::size_t reference_valid = 0;  ///< valid in the reference
  std::size_t both_valid = 0;       ///< valid in both
  std::size_t false_valid = 0;      ///< fast valid, reference invalid (must be 0)
  std::size_t interval_escapes = 0; ///< fast valid but [q_min, q_max] not inside the reference's
  std::string first_problem;        ///< description of the first false valid / escape

  /** \brief Share of reference-valid samples the fast pass keeps (1 when none is valid). */
  double keptShare () const
  {
    return reference_valid ? static_cast<double> (both_valid) / reference_valid : 1.0;
  }

  /** \brief No false valid sample and no interval escape. */
  bool sound () const { return false_valid == 0 && interval_escapes == 0; }
};

/** \brief Compares \a fast with \a exact (same primitive, linear-index order). Throws
 * pcl::BadArgumentException when the sizes differ.
 * \param[in] primitive the grid both belong to
 * \param[in] fast states of the pass under test
 * \param[in] exact reference states (sampleStatesExhaustive())
 * \param[in] tolerance slack, radians, before a fast interval counts as escaping the reference's */
SampleStateComparison compareSampleStates (const GraspEnvelopePrimitive& primitive,
                                           const std::vector<GraspSampleState>& fast,
                                           const std::vector<GraspSampleState>& exact,
                                           float tolerance = 1e-5f);

/** \brief Checks every member of \a envelopes against \a exact: each member must be valid
 * there and the envelope's [q_min, q_max] must lie inside the member's reference interval.
 * \param[in] envelopes envelopes of one primitive
 * \param[in] exact reference states of that primitive (sampleStatesExhaustive())
 * \param[out] first_violation receives a description of the first violation when not null
 * \param[in] tolerance slack on the opening comparison, radians
 * \return the number of violations */
std::size_t verifyEnvelopes (const std::vector<GraspEnvelope>& envelopes,
                             const std::vector<GraspSampleState>& exact,
                             std::string* first_violation = nullptr, float tolerance = 1e-5f);

} // namespace reference
} // namespace grasp_envelope
} // namespace pcl
