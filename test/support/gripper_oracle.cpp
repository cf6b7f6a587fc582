#include "support/gripper_oracle.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>

namespace pcl_ge_test
{

OracleGripper
OracleGripper::fromJsonText (const std::string& text)
{
  const nlohmann::json j = nlohmann::json::parse (text);
  OracleGripper g;
  const auto& palm = j.at ("palm");
  for (int i = 0; i < 3; ++i)
  {
    g.palm_center[i] = palm.at ("center").at (i).get<float> ();
    g.palm_size[i] = palm.at ("size").at (i).get<float> ();
  }
  const auto& finger = j.at ("finger");
  g.finger_base = finger.at ("base").at (1).get<float> ();
  g.finger_length = finger.at ("length").get<float> ();
  g.finger_width = finger.at ("width").get<float> ();
  g.finger_thickness = finger.at ("thickness").get<float> ();
  g.q_open = j.at ("q_open").get<float> ();
  return g;
}

bool
palmHolds (const OracleGripper& g, const Eigen::Vector3f& p, float tolerance)
{
  const Eigen::Vector3f d = (p - g.palm_center).cwiseAbs ();
  return (d.array () <= 0.5f * g.palm_size.array () + tolerance).all ();
}

bool
fingersHold (const OracleGripper& g, float q, const Eigen::Vector3f& p, float tolerance)
{
  // The +y finger at opening q: a box from its base (0, b, 0) along u = (0, sin(q − q0),
  // cos(q − q0)), q0 = asin(b / L), of length L along u, width w along x and thickness t
  // across u in the y–z plane. The −y finger is its mirror image in y.
  const float q0 = std::asin (g.finger_base / g.finger_length);
  const float phi = q - q0;
  for (const float side : {1.f, -1.f})
  {
    const Eigen::Vector3f rel (p.x (), side * p.y () - g.finger_base, p.z ());
    const float along = rel.y () * std::sin (phi) + rel.z () * std::cos (phi);
    const float across = rel.y () * std::cos (phi) - rel.z () * std::sin (phi);
    if (std::abs (rel.x ()) <= 0.5f * g.finger_width + tolerance && along >= -tolerance
        && along <= g.finger_length + tolerance && std::abs (across) <= 0.5f * g.finger_thickness + tolerance)
      return true;
  }
  return false;
}

OracleVerdict
checkPosture (const OracleGripper& g, const Eigen::Isometry3f& gripper_to_map, float q_min, float q_max,
              const std::vector<Eigen::Vector3f>& points, const std::vector<std::uint8_t>& is_target,
              float contact_tolerance, float opening_step)
{
  OracleVerdict v;
  const Eigen::Isometry3f map_to_gripper = gripper_to_map.inverse ();
  const float q_mid = 0.5f * (q_min + q_max);
  // Points near the gripper only: everything the solids can reach lies within this radius.
  const float reach = g.palm_size.norm () + g.palm_center.norm () + g.finger_base + g.finger_length
                      + g.finger_thickness + g.finger_width + contact_tolerance;
  std::vector<Eigen::Vector3f> near;
  std::vector<std::uint8_t> near_target;
  for (std::size_t i = 0; i < points.size (); ++i)
  {
    const Eigen::Vector3f p = map_to_gripper * points[i];
    if (!p.allFinite () || p.norm () > reach)
      continue;
    if (palmHolds (g, p))
      ++v.palm_points;
    if (fingersHold (g, q_mid, p))
      ++v.finger_points;
    // A finger at any opening stays within L + t/2 of its base and within w/2 of x = 0.
    const float swing = g.finger_length + 0.5f * g.finger_thickness + contact_tolerance;
    const Eigen::Vector2f yz_plus (p.y () - g.finger_base, p.z ()), yz_minus (p.y () + g.finger_base, p.z ());
    if (std::abs (p.x ()) > 0.5f * g.finger_width + contact_tolerance
        || (yz_plus.norm () > swing && yz_minus.norm () > swing))
      continue;
    near.push_back (p);
    near_target.push_back (i < is_target.size () ? is_target[i] : 0);
  }
  const int steps = std::max (1, static_cast<int> (std::ceil (q_mid / opening_step)));
  for (int s = 0; s <= steps; ++s)
  {
    const float q = q_mid * (1.f - static_cast<float> (s) / steps);
    bool target = false, other = false;
    for (std::size_t i = 0; i < near.size (); ++i)
      if (fingersHold (g, q, near[i], near_target[i] ? contact_tolerance : 0.f))
        (near_target[i] ? target : other) = true;
    if (target || other)
    {
      v.contact = target && !other;
      v.met_obstacle_first = other;
      v.contact_opening = q;
      break;
    }
  }
  return v;
}

} // namespace pcl_ge_test
