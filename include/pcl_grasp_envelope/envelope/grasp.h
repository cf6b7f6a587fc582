#pragma once

#include <pcl_grasp_envelope/envelope/grasp_envelope_primitive.h>
#include <pcl_grasp_envelope/envelope/gripper_model.h>

#include <Eigen/Geometry>

#include <string>

namespace pcl
{

/** \brief One grasp a robot can execute: a posture of an envelope with everything a motion
 * planner needs around it, all poses in the map frame (docs/gripper.md, "From an envelope to
 * a grasp").
 *
 * - \a pose: the gripper frame (origin at the centre of the palm's front face, z the approach
 *   axis, y the closing axis) in the map frame — the posture the envelope certifies;
 * - \a pre_grasp: \a pose moved back by \a standoff along its own −z (the same orientation):
 *   the arm goes there first, opens the hand to opening() and approaches along +z. Whether
 *   that straight approach is free is checked only when the estimation was asked to
 *   (GraspEnvelopeEstimation::setCheckApproach());
 * - \a tcp and \a flange: the gripper's tool-centre point and flange frame
 *   (GripperModel::getTcpPose(), getFlangePose()) at \a pose, for arms that are commanded by
 *   either;
 * - the opening range (q_min, q_max) in radians, the gripper's own unit; \a width_min and
 *   \a width_max the same range as GripperModel::openingWidth() (for parallel jaws the jaw
 *   width, metres).
 *
 * A value type. Use pose.matrix() for the 4 × 4 homogeneous matrix.
 */
struct Grasp
{
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();      ///< gripper frame → map frame
  Eigen::Isometry3f pre_grasp = Eigen::Isometry3f::Identity (); ///< pose moved by −standoff along its z
  Eigen::Isometry3f tcp = Eigen::Isometry3f::Identity ();       ///< tool-centre point → map frame
  Eigen::Isometry3f flange = Eigen::Isometry3f::Identity ();    ///< flange frame → map frame
  std::string flange_frame = "flange";                          ///< name of the flange frame
  float standoff = 0.f;      ///< distance from pre_grasp to pose along the approach axis, metres
  float q_min = 0.f;         ///< opening range, lower end (exclusive), radians
  float q_max = 0.f;         ///< opening range, upper end (exclusive), radians
  float width_min = 0.f;     ///< GripperModel::openingWidth (q_min), metres
  float width_max = 0.f;     ///< GripperModel::openingWidth (q_max), metres
  float width = 0.f;         ///< GripperModel::openingWidth (opening()), metres
  bool parallel_jaw = false; ///< the widths are jaw widths (GripperModel::Kinematics::PARALLEL_JAW)
  GraspEnvelopePrimitive::Index index{{0, 0, 0}};        ///< the sample's grid index (i, j, k)
  Eigen::Vector3f parameters = Eigen::Vector3f::Zero (); ///< the sample's parameters, grid-axis order
  int envelope_rank = 0;                                 ///< rank of the envelope it comes from

  /** \brief The pre-grasp opening to command: the middle of (q_min, q_max), radians. */
  float opening () const { return 0.5f * (q_min + q_max); }

  /** \brief A grasp at \a gripper_in_map with openings (\a q_min, \a q_max) for \a gripper and
   * a pre-grasp \a standoff (metres, ≥ 0) behind it. */
  static Grasp atPose (const Eigen::Isometry3f& gripper_in_map, float q_min, float q_max,
                       const GripperModel& gripper, float standoff);

  /** \brief The pose moved by \a distance (metres) along its own −z: the pre-grasp at another
   * stand-off, or the straight retreat after grasping. */
  Eigen::Isometry3f backedOff (float distance) const;
};

} // namespace pcl
