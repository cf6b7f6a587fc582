#pragma once

#include <pcl_grasp_envelope/envelope/grasp_envelope.h>
#include <pcl_grasp_envelope/envelope/gripper_model.h>

#include <Eigen/Geometry>

#include <array>
#include <string>
#include <vector>

namespace pcl
{

/** \brief One Task Space Region (Berenson, Srinivasa, Kuffner, "Task Space Regions", IJRR 2011):
 * a frame w (\a T0_w, relative to the frame the region is attached to), bounds \a Bw on a
 * displacement d = (x, y, z, roll, pitch, yaw) in w, and the end-effector offset \a Tw_e.
 *
 * The region holds the poses T0_w · T(d) · Tw_e for d within Bw, where T(d) has the
 * translation (x, y, z) and the rotation Rz(yaw) · Ry(pitch) · Rx(roll) (fixed-axis roll,
 * pitch, yaw; the translation is not rotated). Units: metres, radians (docs/tsr_format.md).
 */
struct TaskSpaceRegion
{
  Eigen::Isometry3f T0_w = Eigen::Isometry3f::Identity (); ///< the region's frame w
  Eigen::Isometry3f Tw_e = Eigen::Isometry3f::Identity (); ///< end-effector offset in w
  /** \brief Bounds [lower, upper] of x, y, z (m), roll, pitch, yaw (rad), in that order. */
  std::array<std::array<float, 2>, 6> Bw{};

  /** \brief T(d): translation (d[0], d[1], d[2]), rotation Rz(d[5]) · Ry(d[4]) · Rx(d[3]). */
  static Eigen::Isometry3f displacement (const Eigen::Matrix<float, 6, 1>& d);

  /** \brief T0_w · T(d) · Tw_e. */
  Eigen::Isometry3f pose (const Eigen::Matrix<float, 6, 1>& d) const
  {
    return T0_w * displacement (d) * Tw_e;
  }

  /** \brief d within Bw (± \a tolerance). */
  bool inBounds (const Eigen::Matrix<float, 6, 1>& d, float tolerance = 0.f) const;
};

/** \brief A TSR chain: regions composed left to right, each attached to the end frame of the one
 * before (the first to the map frame). A chain pose is the product over the regions of
 * T0_w(i) · T(d_i) · Tw_e(i). Carries what a planner needs beside the pose: the opening range
 * and the envelope's rank and quality.
 */
struct TaskSpaceRegionChain
{
  std::vector<TaskSpaceRegion> regions; ///< the chain, first attached to the map frame
  int envelope_rank = 0;                ///< rank of the envelope it represents
  std::size_t quality = 0;              ///< the envelope's Q
  float q_min = 0.f;                    ///< opening range, radians (exclusive ends)
  float q_max = 0.f;                    ///< opening range, radians (exclusive ends)

  /** \brief The chain's gripper pose (map frame) for one displacement per region. Throws
   * pcl::BadArgumentException when \a d has another size than regions. */
  Eigen::Isometry3f pose (const std::vector<Eigen::Matrix<float, 6, 1>>& d) const;
};

/** \brief The TSR chain of an envelope's parameter box (docs/tsr_format.md): exactly the gripper
 * poses (gripper frame, map frame) of the primitive's family whose parameters lie within the
 * envelope's parameter bounds — the poses GraspEnvelope::contains() accepts at orientation
 * tolerance 0, the continuous hull of the member samples.
 *
 * - cylinder (d, α, h): region 1 = the primitive pose turned to the middle angle, yaw within
 *   ± half the angular width; region 2 = x ∈ [d bounds], z ∈ [h bounds], Tw_e the sample
 *   orientation at α = 0;
 * - sphere (r, φ, θ): region 1 = the primitive pose turned to the middle azimuth, yaw within
 *   ± half the azimuth width, pitch ∈ [θ bounds]; region 2 = z ∈ [r bounds], Tw_e the sample
 *   orientation at the pole.
 * The angular range is centred on w so that yaw bounds stay within [−π, π], also for a box
 * that crosses the 0 / 2π border.
 */
TaskSpaceRegionChain taskSpaceRegionChain (const GraspEnvelope& envelope);

/** \brief The TSR document of docs/tsr_format.md for \a envelopes (one chain each) of \a gripper:
 * JSON text. The chains bound the gripper frame; the document also gives the TCP and flange
 * frames in the gripper frame, by which a planner post-multiplies a chain pose.
 * \param[in] envelopes the envelopes, best first
 * \param[in] gripper their gripper (TCP, flange, widths)
 * \param[in] indent JSON indentation; -1 for one line */
std::string taskSpaceRegionsJson (const std::vector<GraspEnvelope>& envelopes, const GripperModel& gripper,
                                  int indent = 2);

/** \brief Options of the MoveIt grasp list (moveitGraspsYaml()). */
struct MoveItGraspOptions
{
  std::string frame_id = "map";               ///< frame of the grasp poses (the envelopes' map frame)
  float standoff = 0.1f;                      ///< pre-grasp approach desired distance, metres
  float min_approach = 0.05f;                 ///< pre-grasp approach minimum distance, metres
  float retreat = 0.1f;                       ///< post-grasp retreat desired distance, metres
  float min_retreat = 0.05f;                  ///< post-grasp retreat minimum distance, metres
  std::string joint_name = "gripper_opening"; ///< the one opening joint in the postures
  std::size_t max_per_envelope = 0;           ///< grasps per envelope, most central first; 0 = all members
};

/** \brief A MoveIt-style grasp list (moveit_msgs/Grasp fields) as YAML (docs/moveit_grasps_format.md):
 * per envelope its members, the representative first and then by distance from the box centre
 * in grid cells. grasp_pose is the pose of the gripper's flange (MoveIt poses an end effector
 * by its parent link), approach and retreat directions are in the flange frame (along the
 * gripper's +z and −z), postures give the opening in the gripper's unit: the jaw width
 * (metres) for parallel jaws, the opening angle (radians) otherwise; the pre-grasp posture is
 * the middle of the envelope's opening range, the grasp posture closed. */
std::string moveitGraspsYaml (const std::vector<GraspEnvelope>& envelopes, const GripperModel& gripper,
                              const MoveItGraspOptions& options = MoveItGraspOptions ());

/** \brief Writes \a text to \a path; false, logged, when it cannot be written.
 * \param[in] path the file
 * \param[in] text the contents
 * \param[out] error receives the reason when not null */
bool saveGraspExport (const std::string& path, const std::string& text, std::string* error = nullptr);

} // namespace pcl
