#pragma once

#include <pcl_grasp_envelope/envelope/grasp.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_primitive.h>
#include <pcl_grasp_envelope/envelope/grasp_sample_state.h>
#include <pcl_grasp_envelope/envelope/gripper_model.h>
#include <pcl_grasp_envelope/envelope/index_box.h>

#include <Eigen/Geometry>

#include <array>
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace pcl
{

/** \brief One Cartesian inequality of a grasp envelope, in the map frame (metres, radians).
 *
 * All but APPROACH_CONE constrain the gripper's origin p (the centre of the palm's front
 * face); APPROACH_CONE constrains its approach axis z.
 * - PLANE: normal · p ≤ offset (normal = \a direction, offset = \a upper).
 * - DISTANCE_TO_AXIS: distance from p to the line through \a point along \a direction in
 *   [lower, upper] (cylinder d bounds).
 * - DISTANCE_TO_POINT: |p − point| in [lower, upper] (sphere r bounds).
 * - POLAR_ANGLE: angle between p − point and \a direction in [lower, upper] (sphere θ bounds).
 * - ANGULAR_SECTOR: the angle of p about the axis (\a point, \a direction), measured from
 *   \a reference counter-clockwise, lies in the sector that starts at \a lower and spans
 *   upper − lower (< 2π). Used for sectors wider than π, which two planes cannot express.
 * - APPROACH_CONE: angle between the gripper's z axis and \a direction ≤ upper.
 *
 * Sectors up to π wide are written as two PLANE constraints through the primitive's axis.
 */
struct CartesianConstraint
{
  /** \brief The kind of inequality (see the struct description). */
  enum class Type
  {
    PLANE,             ///< normal · p ≤ offset
    DISTANCE_TO_AXIS,  ///< distance of p to a line in [lower, upper]
    DISTANCE_TO_POINT, ///< distance of p to a point in [lower, upper]
    POLAR_ANGLE,       ///< angle of p − point to an axis in [lower, upper]
    ANGULAR_SECTOR,    ///< angle of p about an axis in a sector wider than π
    APPROACH_CONE      ///< angle of the gripper's z axis to a direction ≤ upper
  };

  Type type = Type::PLANE;                               ///< the kind of inequality
  Eigen::Vector3f point = Eigen::Vector3f::Zero ();      ///< axis point / centre (map frame)
  Eigen::Vector3f direction = Eigen::Vector3f::UnitZ (); ///< plane normal / axis / cone axis (unit)
  Eigen::Vector3f reference
    = Eigen::Vector3f::UnitX (); ///< zero-angle direction of ANGULAR_SECTOR (unit, ⊥ direction)
  float lower = 0.f;             ///< lower bound (unused by PLANE, APPROACH_CONE)
  float upper = 0.f;             ///< upper bound, plane offset or cone half-angle

  /** \brief JSON / message name: "plane", "distance_to_axis", "distance_to_point",
   * "polar_angle", "angular_sector", "approach_cone". */
  static const char* typeName (Type type);

  /** \brief Parses typeName(); false when unknown. */
  static bool typeFromName (const std::string& name, Type& type);

  /** \brief Amount by which the gripper pose (map frame) violates the constraint: ≤ 0 when
   * satisfied; in metres for PLANE, DISTANCE_* and ANGULAR_SECTOR (the distance to the
   * sector's nearer bounding half-plane), radians for POLAR_ANGLE and APPROACH_CONE. */
  float violation (const Eigen::Isometry3f& gripper_in_map) const;

  /** \brief violation(pose) ≤ tolerance. */
  bool satisfiedBy (const Eigen::Isometry3f& gripper_in_map, float tolerance = 1e-5f) const
  {
    return violation (gripper_in_map) <= tolerance;
  }
};

/** \brief A sample of S inside an envelope: grid index, gripper pose in the map frame and the
 * sample's own opening interval (rad). */
struct GraspEnvelopeMember
{
  GraspEnvelopePrimitive::Index index{{0, 0, 0}};          ///< grid index (i, j, k)
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity (); ///< gripper pose, map frame
  float q_min = 0.f;                                       ///< the sample's smallest valid opening, rad
  float q_max = 0.f;                                       ///< the sample's largest valid opening, rad
};

/** \brief A grasp envelope (paper Sec. III-D, Eq. 1): a box of the primitive's sample grid in
 * which every sample is valid over one common opening interval [q_min, q_max], with its
 * parameter bounds and Cartesian constraints in the map frame.
 *
 * Parameter bounds are the sample values of the box's first and last cells per axis (the
 * hull of the member samples, no half-step padding): [value(lo), value(hi)]; on a wrap axis
 * a box that crosses the border has upper < lower, and a whole ring has the axis' full range
 * [min, max]. Quality Q = the number of valid samples inside = the member count.
 */
struct GraspEnvelope
{
  using Ptr = std::shared_ptr<GraspEnvelope>;            ///< shared pointer
  using ConstPtr = std::shared_ptr<const GraspEnvelope>; ///< shared pointer to const

  int rank = 0;                                           ///< 0 for the best envelope
  GraspEnvelopePrimitive primitive;                       ///< grid and pose (map frame) it lives in
  IndexBox index_box;                                     ///< cells of the grid
  std::array<std::array<float, 2>, 3> parameter_bounds{}; ///< per grid axis [lower, upper], m / rad
  float q_min = 0.f;                                      ///< common opening interval: lower end, rad
  float q_max = 0.f;                                      ///< common opening interval: upper end, rad
  std::size_t quality = 0;                                ///< valid samples inside (Q)
  std::vector<GraspEnvelopeMember> samples;               ///< the member samples
  std::vector<CartesianConstraint> constraints;           ///< typed constraints, map frame

  /** \brief Builds the envelope of \a box of \a primitive (posed in the map frame): parameter
   * bounds, constraints and, from \a states (one per sample, linear-index order), the
   * members and their q bounds. The envelope's [q_min, q_max] is the intersection of the
   * members' intervals. Throws pcl::BadArgumentException when the box does not fit the grid,
   * \a states has the wrong size or a cell of the box is not valid. */
  static GraspEnvelope fromBox (const GraspEnvelopePrimitive& primitive, const IndexBox& box,
                                const std::vector<GraspSampleState>& states, int rank = 0);

  /** \brief Parameter bounds of \a box of \a primitive (see the class description). */
  static std::array<std::array<float, 2>, 3> parameterBounds (const GraspEnvelopePrimitive& primitive,
                                                              const IndexBox& box);

  /** \brief The typed Cartesian constraints of \a box of \a primitive, map frame: distance to
   * the axis (cylinder) or centre (sphere); two height planes (cylinder) or a polar-angle
   * bound (sphere); the angular sector as two planes through the axis (≤ π wide) or an
   * ANGULAR_SECTOR (wider; none for a whole ring); an approach cone bounding the approach
   * directions of the box (none for a whole ring of the cylinder). */
  static std::vector<CartesianConstraint> cartesianConstraints (const GraspEnvelopePrimitive& primitive,
                                                                const IndexBox& box);

  /** \brief True when the parameters (grid-axis order) lie within parameter_bounds (± \a
   * tolerance, m / rad; angles modulo 2π on the wrap axis). */
  bool containsParameters (const Eigen::Vector3f& p, float tolerance = 1e-5f) const;

  /** \brief True when the gripper pose (map frame) is a posture of the primitive's family
   * (rotation within \a orientation_tolerance rad of the primitive's pose at its
   * parameters), its parameters lie within the bounds and \a q lies strictly inside
   * (q_min, q_max). Agrees with the index box: a sample's pose is contained exactly when
   * its index is in the box, and any contained pose's nearest sample is a member. */
  bool contains (const Eigen::Isometry3f& gripper_in_map, float q, float orientation_tolerance = 1e-2f) const;

  /** \brief True when the gripper pose satisfies every Cartesian constraint (± \a tolerance). */
  bool satisfiesConstraints (const Eigen::Isometry3f& gripper_in_map, float tolerance = 1e-5f) const;

  // ------------------------------------------------------------ grasps out of the envelope
  /** \brief Number of members: samples.size(), or the box's volume when the members were not
   * listed (an envelope read from JSON written without samples; every cell of an envelope's box
   * is a valid sample). */
  std::size_t memberCount () const;

  /** \brief Grid index of member \a n (< memberCount()): samples[n].index, or the n-th cell of
   * the box (axis 2 fastest, from lo) when the members were not listed. */
  GraspEnvelopePrimitive::Index memberIndex (std::size_t n) const;

  /** \brief Gripper pose (map frame) of member \a n. */
  Eigen::Isometry3f memberPose (std::size_t n) const;

  /** \brief Position in the member list of the sample \a index; -1 when it is not a member. */
  long findMember (const GraspEnvelopePrimitive::Index& index) const;

  /** \brief The box's centre cell: lo + ⌊(extent − 1) / 2⌋ on every axis, taken modulo the axis
   * size, so that on the angular axis a box that crosses the border has its centre between its
   * ends the short way round, not at the mean of the bounds. A member. */
  GraspEnvelopePrimitive::Index representativeIndex () const;

  /** \brief Distance between two gripper poses used by nearestMember(): |Δp| + \a
   * metres_per_radian · angle(ΔR), metres. */
  static float poseDistance (const Eigen::Isometry3f& a, const Eigen::Isometry3f& b, float metres_per_radian);

  /** \brief Position of the member nearest to \a gripper_in_map (the arm's current gripper
   * pose, map frame) under poseDistance(); ties go to the earlier member. Throws
   * pcl::BadArgumentException for an envelope without members or a negative weight.
   * \param[in] gripper_in_map the current gripper pose, map frame
   * \param[in] metres_per_radian weight of the rotation angle against the translation (default
   * 0.1 m per radian: a turn of 0.1 rad counts like 1 cm) */
  std::size_t nearestMember (const Eigen::Isometry3f& gripper_in_map, float metres_per_radian = 0.1f) const;

  /** \brief Member \a n as a Grasp for \a gripper (the envelope's gripper: TCP, flange, widths)
   * with a pre-grasp \a standoff metres behind it. The opening range is the envelope's common
   * interval (q_min, q_max), valid for every member. Throws pcl::BadArgumentException when \a n
   * is not a member. */
  Grasp grasp (std::size_t n, const GripperModel& gripper, float standoff = 0.1f) const;

  /** \brief grasp() of the representative member (representativeIndex()). */
  Grasp representativeGrasp (const GripperModel& gripper, float standoff = 0.1f) const;

  /** \brief grasp() of nearestMember (\a gripper_in_map, \a metres_per_radian). */
  Grasp nearestGrasp (const Eigen::Isometry3f& gripper_in_map, const GripperModel& gripper,
                      float standoff = 0.1f, float metres_per_radian = 0.1f) const;

  /** \brief Every member as a Grasp, in member order. */
  std::vector<Grasp> grasps (const GripperModel& gripper, float standoff = 0.1f) const;
};

} // namespace pcl
