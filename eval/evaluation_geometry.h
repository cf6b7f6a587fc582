#pragma once
// Ground-truth geometry of the evaluation: the simulator's true meshes sampled densely, the
// exact posture check (test/support/gripper_oracle.h, written from the documented gripper
// model and sharing no code with the library's fast path) and the geometric grasp-success test.

#include <pcl_grasp_envelope/envelope/gripper_model.h>
#include <pcl_grasp_envelope/simulation/simulated_scene.h>

#include <Eigen/Geometry>

#include <cstdint>
#include <string>
#include <vector>

#include "support/gripper_oracle.h"

namespace pcl_ge_eval
{

/** \brief Points sampled on the true surfaces of a simulated scene (map frame): position,
 * outward normal of the triangle it lies on, and the instance id (0 for the background). */
struct TruthCloud
{
  std::vector<Eigen::Vector3f> points;  ///< sample positions, metres
  std::vector<Eigen::Vector3f> normals; ///< outward unit normals
  std::vector<std::uint32_t> ids;       ///< instance id, 0 = background

  /** \brief Number of samples. */
  std::size_t size () const { return points.size (); }
};

/** \brief Samples every triangle of the scene that meets \a region on a grid of about
 * \a object_spacing (objects) or \a background_spacing (floor, shelf, table; flat, so a coarser
 * grid still holds a point in every gripper solid that crosses them), metres, keeping the
 * samples inside \a region (map frame). */
TruthCloud sampleScene (const pcl::SimulatedScene& scene, float object_spacing, float background_spacing,
                        const Eigen::AlignedBox3f& region);

/** \brief The oracle's gripper from the library's model (the documented solids). */
pcl_ge_test::OracleGripper oracleGripper (const pcl::GripperModel& gripper);

/** \brief A k-d-tree-free spatial hash over a TruthCloud for radius queries. */
class TruthIndex
{
public:
  /** \brief Indexes \a cloud (kept by reference) in cubes of \a cell metres. */
  TruthIndex (const TruthCloud& cloud, float cell);
  /** \brief Indices of the samples within \a radius of \a centre. */
  void radius (const Eigen::Vector3f& centre, float radius, std::vector<int>& out) const;
  /** \brief The indexed cloud. */
  const TruthCloud& cloud () const { return cloud_; }

private:
  const TruthCloud& cloud_;
  float cell_;
  std::vector<std::pair<std::uint64_t, int>> keys_; // (cube key, sample), sorted
};

/** \brief The oracle's verdict of one posture against the truth near it: the palm and the
 * fingers at the mid opening free of every true surface, and contact (closing from the mid
 * opening, the first surface met is the target within \a contact_tolerance). */
pcl_ge_test::OracleVerdict checkTruthPosture (const pcl_ge_test::OracleGripper& g, const TruthIndex& index,
                                              std::uint32_t target_id, const Eigen::Isometry3f& pose,
                                              float q_min, float q_max, float contact_tolerance);

/** \brief How far the closing fingers stay from \a points (map frame): the smallest of the
 * tolerances 1, 2, 5, 10, 20, 40 mm by which the fingers must grow so that, at some opening in
 * [0, \a q], one holds a point; −1 when even 40 mm holds none. For diagnosing postures that
 * close on nothing. */
float closingGap (const pcl_ge_test::OracleGripper& g, const Eigen::Isometry3f& pose, float q,
                  const std::vector<Eigen::Vector3f>& points);

/** \brief Outcome of the geometric grasp-success test (see graspSuccess()). */
struct SuccessVerdict
{
  bool approach_free = false; ///< the straight approach from the pre-grasp meets nothing
  bool final_free = false;    ///< the final posture at the commanded opening meets nothing
  bool two_contacts = false;  ///< each closing finger first meets the target
  bool in_cones = false;      ///< the contact line lies inside both friction cones
  /** \brief Larger angle between the contact line and an inward normal, radians (−1: no two
   * target contacts). */
  float cone_angle = -1.f;
  std::string failure; ///< what failed first ("" on success)

  /** \brief All four conditions hold. */
  bool success () const { return approach_free && final_free && two_contacts && in_cones; }
};

/** \brief Geometric grasp success without a robot. With the gripper opened to \a q (the
 * commanded pre-grasp opening), the straight approach from \a standoff behind \a pose along
 * its approach axis (gripper z) to \a pose, sampled every 2 mm, holds no true surface in the
 * palm or a finger (approach_free; at \a pose: final_free); then each finger closes on its own
 * from \a q in steps of 0.005 rad until it holds a surface sample: both must meet the target
 * first (two_contacts), and the line between the two contact points must lie inside the
 * friction cone (half-angle atan \a mu) about the inward surface normal at each (in_cones).
 * The samples of the target are taken moved by \a target_shift (map frame; the obstacles stay):
 * the target displaced before execution. */
SuccessVerdict graspSuccess (const pcl_ge_test::OracleGripper& g, const TruthIndex& index,
                             std::uint32_t target_id, const Eigen::Isometry3f& pose, float q, float standoff,
                             float mu, const Eigen::Vector3f& target_shift = Eigen::Vector3f::Zero ());

} // namespace pcl_ge_eval
