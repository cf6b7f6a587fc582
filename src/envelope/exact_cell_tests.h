#pragma once
// Exact tests of one sample's gripper solids against scene cells (axis-aligned cubes of the map
// frame), the narrow phase of the collision pass: the palm box against a cube by the separating
// axis theorem, the finger sweep against a cube through the cube's circumscribed sphere
// (GripperModel::fingerCoverHull() with the half diagonal as margin), refined over the cube's
// eight children for whole coarse cells.

#include <pcl_grasp_envelope/envelope/gripper_model.h>

#include <Eigen/Geometry>

namespace pcl
{
namespace grasp_envelope
{
namespace detail
{

/** The palm and finger tests of one gripper against cubes, for one sample at a time. */
class SampleSolidTests
{
public:
  explicit SampleSolidTests (const GripperModel& gripper);

  /** Sets the sample: \a map_to_gripper maps map-frame points into its gripper frame. */
  void setSample (const Eigen::Isometry3f& map_to_gripper);

  /** True when the palm box intersects the cube of centre \a centre_map (map frame) and half
   * edge \a half (exact: no separating axis among the 15 of the two boxes). */
  bool palmHits (const Eigen::Vector3f& centre_map, float half) const;

  /** The openings at which a finger may meet the cube (hull of the cover intervals of its
   * circumscribed sphere); false when no finger reaches it at any opening. */
  bool fingerHull (const Eigen::Vector3f& centre_map, float half, OpeningInterval& hull) const;

  /** As fingerHull(), over the cube's eight children (the union of their hulls): tighter for
   * large cubes. */
  bool fingerHullRefined (const Eigen::Vector3f& centre_map, float half, OpeningInterval& hull) const;

private:
  const GripperModel& gripper_;
  Eigen::Vector3f palm_centre_, palm_half_;
  Eigen::Isometry3f to_gripper_ = Eigen::Isometry3f::Identity ();
  Eigen::Matrix3f abs_rotation_ = Eigen::Matrix3f::Identity (); // |R| + ε, R: map axes in the gripper frame
};

} // namespace detail
} // namespace grasp_envelope
} // namespace pcl
