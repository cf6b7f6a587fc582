#pragma once
// An oracle for grasp postures written from the documented gripper model alone
// (docs/envelope_json.md "gripper", docs/architecture.md "Gripper solids"): point-in-box tests
// of the palm and of both fingers at densely sampled openings. It shares no code with the
// library (not GripperModel, not its cover intervals or boxes, not the sample-state rules,
// not any map's cells), so a bug in the fast path cannot hide in it.

#include <Eigen/Geometry>

#include <cstdint>
#include <string>
#include <vector>

namespace pcl_ge_test
{

/** The gripper solids as the envelope JSON states them (gripper frame: z approach, y closing). */
struct OracleGripper
{
  Eigen::Vector3f palm_center = Eigen::Vector3f::Zero ();
  Eigen::Vector3f palm_size = Eigen::Vector3f::Zero ();
  float finger_base = 0.f;      // b: the +y finger's base is (0, b, 0)
  float finger_length = 0.f;    // L
  float finger_width = 0.f;     // w, along x
  float finger_thickness = 0.f; // t, across the finger direction in the y–z plane
  float q_open = 0.f;

  /** From the "gripper" object of an envelope JSON document (text); throws on a missing field. */
  static OracleGripper fromJsonText (const std::string& gripper_object_json);
};

/** Point \a p (gripper frame) inside the palm box grown by \a tolerance (metres, may be < 0). */
bool palmHolds (const OracleGripper& g, const Eigen::Vector3f& p, float tolerance = 0.f);

/** Point \a p (gripper frame) inside either finger at opening \a q, grown by \a tolerance. */
bool fingersHold (const OracleGripper& g, float q, const Eigen::Vector3f& p, float tolerance = 0.f);

/** What the oracle finds for one posture against scene points (map frame). */
struct OracleVerdict
{
  std::size_t palm_points = 0;   ///< scene points inside the palm
  std::size_t finger_points = 0; ///< scene points inside a finger at the mid opening
  /** Closing from the mid opening of [q_min, q_max] down to 0 in small steps, the first scene
   * point a finger meets is a target point (and some point is met). */
  bool contact = false;
  bool met_obstacle_first = false; ///< the first point met belongs to something else
  float contact_opening = -1.f;    ///< opening at which the first point is met, rad

  bool collisionFree () const { return palm_points == 0 && finger_points == 0; }
};

/** Checks one posture (gripper-to-map pose, opening range) against \a points with
 * \a is_target flags. \a contact_tolerance grows the fingers for the contact test only
 * (points within it count as met); the collision counts use the exact solids.
 * \a opening_step is the closing step, radians. */
OracleVerdict checkPosture (const OracleGripper& g, const Eigen::Isometry3f& gripper_to_map, float q_min,
                            float q_max, const std::vector<Eigen::Vector3f>& points,
                            const std::vector<std::uint8_t>& is_target, float contact_tolerance,
                            float opening_step = 0.005f);

} // namespace pcl_ge_test
