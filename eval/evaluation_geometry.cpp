#include "evaluation_geometry.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace pcl_ge_eval
{

namespace
{

void
sampleTriangle (const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c, float spacing,
                const Eigen::AlignedBox3f& region, std::uint32_t id, const Eigen::Vector3f& shift,
                TruthCloud& out)
{
  Eigen::AlignedBox3f box;
  box.extend (a).extend (b).extend (c);
  if (!box.intersects (region))
    return;
  const Eigen::Vector3f n_raw = (b - a).cross (c - a);
  if (!(n_raw.norm () > 0.f))
    return;
  const Eigen::Vector3f n = n_raw.normalized ();
  // rows from edge a-b towards c, about one spacing apart in both directions
  const float height = n_raw.norm () / std::max ((b - a).norm (), 1e-9f);
  const int rows = std::max (1, static_cast<int> (std::ceil (height / spacing)));
  for (int r = 0; r <= rows; ++r)
  {
    const float t = static_cast<float> (r) / rows;
    const Eigen::Vector3f from = a + t * (c - a), to = b + t * (c - b);
    const int m = std::max (1, static_cast<int> (std::ceil ((to - from).norm () / spacing)));
    for (int i = 0; i <= m; ++i)
    {
      const Eigen::Vector3f p = from + (to - from) * (static_cast<float> (i) / m);
      if (region.contains (p))
      {
        out.points.push_back (p + shift);
        out.normals.push_back (n);
        out.ids.push_back (id);
      }
    }
  }
}

void
sampleMesh (const pcl::IndexedTriangleMesh& mesh, float spacing, const Eigen::AlignedBox3f& region,
            std::uint32_t id, const Eigen::Vector3f& shift, TruthCloud& out)
{
  for (const auto& t : mesh.triangles)
    sampleTriangle (mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]], spacing, region, id, shift,
                    out);
}

std::uint64_t
cubeKey (const Eigen::Vector3f& p, float cell)
{
  const auto c
    = [&] (float v) { return static_cast<std::uint64_t> (std::floor (v / cell) + (1 << 20)) & 0x1fffff; };
  return (c (p.x ()) << 42) | (c (p.y ()) << 21) | c (p.z ());
}

// The fingers at opening q, the documented model: each a box from its base (0, ±b, 0) of
// length L along u = (0, sin(q − q0), cos(q − q0)), q0 = asin(b / L), width w along x,
// thickness t across u in the y–z plane; the −y finger is the mirror image of the +y one. The
// angle's sine and cosine are computed once per opening, not once per point.
struct FingersAt
{
  FingersAt (const pcl_ge_test::OracleGripper& g, float q) : g (g)
  {
    const float phi = q - std::asin (g.finger_base / g.finger_length);
    s = std::sin (phi), c = std::cos (phi);
  }
  // the finger on side +1 (+y) or −1 holds p (gripper frame), grown by tol
  bool holds (float side, const Eigen::Vector3f& p, float tol) const
  {
    const float ry = side * p.y () - g.finger_base;
    const float along = ry * s + p.z () * c;
    const float across = ry * c - p.z () * s;
    return std::abs (p.x ()) <= 0.5f * g.finger_width + tol && along >= -tol && along <= g.finger_length + tol
           && std::abs (across) <= 0.5f * g.finger_thickness + tol;
  }
  const pcl_ge_test::OracleGripper& g;
  float s = 0.f, c = 1.f;
};

float
gripperReach (const pcl_ge_test::OracleGripper& g)
{
  // the solids' farthest point from the gripper origin: a palm corner, or a finger's far edge
  // (within its length and half thickness of its base, and half its width off x = 0)
  const float palm = g.palm_center.norm () + 0.5f * g.palm_size.norm ();
  const float finger
    = std::hypot (g.finger_base + g.finger_length + 0.5f * g.finger_thickness, 0.5f * g.finger_width);
  return std::max (palm, finger) + 0.003f;
}

} // namespace

TruthCloud
sampleScene (const pcl::SimulatedScene& scene, float object_spacing, float background_spacing,
             const Eigen::AlignedBox3f& region)
{
  TruthCloud out;
  for (const auto& s : scene.background)
    sampleMesh (s.mesh, background_spacing, region, 0, Eigen::Vector3f::Zero (), out);
  for (const auto& o : scene.objects)
    sampleMesh (o.mesh, object_spacing, region, o.id, Eigen::Vector3f::Zero (), out);
  return out;
}

pcl_ge_test::OracleGripper
oracleGripper (const pcl::GripperModel& gripper)
{
  pcl_ge_test::OracleGripper g;
  g.palm_center = gripper.getPalmCenter ();
  g.palm_size = gripper.getPalmSize ();
  g.finger_base = gripper.getFingerBaseOffset ();
  g.finger_length = gripper.getFingerLength ();
  g.finger_width = gripper.getFingerWidth ();
  g.finger_thickness = gripper.getFingerThickness ();
  g.q_open = gripper.getOpeningMax ();
  return g;
}

TruthIndex::TruthIndex (const TruthCloud& cloud, float cell) : cloud_ (cloud), cell_ (cell)
{
  keys_.reserve (cloud.size ());
  for (std::size_t i = 0; i < cloud.size (); ++i)
    keys_.emplace_back (cubeKey (cloud.points[i], cell), static_cast<int> (i));
  std::sort (keys_.begin (), keys_.end ());
}

void
TruthIndex::radius (const Eigen::Vector3f& centre, float r, std::vector<int>& out) const
{
  out.clear ();
  const int n = static_cast<int> (std::ceil (r / cell_));
  const float r2 = r * r;
  for (int dx = -n; dx <= n; ++dx)
    for (int dy = -n; dy <= n; ++dy)
      for (int dz = -n; dz <= n; ++dz)
      {
        const std::uint64_t key = cubeKey (centre + cell_ * Eigen::Vector3f (dx, dy, dz), cell_);
        auto it = std::lower_bound (keys_.begin (), keys_.end (), std::make_pair (key, -1));
        for (; it != keys_.end () && it->first == key; ++it)
          if ((cloud_.points[it->second] - centre).squaredNorm () <= r2)
            out.push_back (it->second);
      }
}

pcl_ge_test::OracleVerdict
checkTruthPosture (const pcl_ge_test::OracleGripper& g, const TruthIndex& index, std::uint32_t target_id,
                   const Eigen::Isometry3f& pose, float q_min, float q_max, float contact_tolerance)
{
  std::vector<int> near;
  index.radius (pose.translation (), gripperReach (g) + contact_tolerance, near);
  // Only samples that can change the verdict go to the oracle: those in the palm, and those a
  // finger (grown by the contact tolerance) can hold at some opening between the mid opening
  // and closed — a finger at angle φ holds p only when p lies within L + tol of its base and
  // its direction from the base is within asin(T / ρ) of φ (T the grown half thickness, ρ the
  // distance from the base). A superset, so the oracle's counts and contact are unchanged; it
  // spares the oracle the samples of the far surfaces in the reach of the palm.
  const Eigen::Isometry3f to_gripper = pose.inverse ();
  const float q0 = std::asin (g.finger_base / g.finger_length);
  const float phi_lo = -q0, phi_hi = 0.5f * (q_min + q_max) - q0;
  const float tol = std::max (contact_tolerance, 0.f) + 1e-4f;
  const float half_t = 0.5f * g.finger_thickness + tol;
  const float max_rho = std::hypot (g.finger_length + tol, half_t);
  const auto mayMatter = [&] (const Eigen::Vector3f& p)
  {
    if (pcl_ge_test::palmHolds (g, p, 1e-4f))
      return true;
    if (std::abs (p.x ()) > 0.5f * g.finger_width + tol)
      return false;
    for (const float side : {1.f, -1.f})
    {
      const float ry = side * p.y () - g.finger_base;
      const float rho = std::hypot (ry, p.z ());
      if (rho > max_rho)
        continue;
      if (rho <= half_t)
        return true;
      const float theta = std::atan2 (ry, p.z ()); // the finger's direction at φ is (sin φ, cos φ)
      float off = 0.f;
      if (theta < phi_lo)
        off = std::min (phi_lo - theta, theta + 2.f * static_cast<float> (M_PI) - phi_hi);
      else if (theta > phi_hi)
        off = std::min (theta - phi_hi, phi_lo + 2.f * static_cast<float> (M_PI) - theta);
      if (off <= std::asin (half_t / rho) + 1e-3f)
        return true;
    }
    return false;
  };
  std::vector<int> kept;
  std::vector<Eigen::Vector3f> local;
  for (const int k : near)
  {
    const Eigen::Vector3f p = to_gripper * index.cloud ().points[k];
    if (mayMatter (p))
      kept.push_back (k), local.push_back (p);
  }
  // The oracle closes the fingers from the mid opening in its steps until one holds a sample.
  // Samples first held only at a later step cannot change its verdict: scan the same steps with
  // the fingers grown by eps and keep what they hold, until the fingers shrunk by eps hold
  // something (the oracle's first hit is at that step or earlier), then give the oracle the
  // samples held so far and those in the palm. A superset of what it meets, so the verdict is
  // its own on all samples.
  const float eps = 2e-4f;
  const float q_mid = 0.5f * (q_min + q_max);
  const int steps = std::max (1, static_cast<int> (std::ceil (q_mid / 0.005f))); // the oracle's step
  std::vector<std::uint8_t> give (kept.size (), 0), target (kept.size (), 0);
  for (std::size_t i = 0; i < kept.size (); ++i)
  {
    target[i] = index.cloud ().ids[kept[i]] == target_id ? 1 : 0;
    give[i] = pcl_ge_test::palmHolds (g, local[i], 1e-4f) ? 1 : 0;
  }
  for (int s = 0; s <= steps; ++s)
  {
    const FingersAt f (g, q_mid * (1.f - static_cast<float> (s) / steps));
    bool met = false;
    for (std::size_t i = 0; i < kept.size (); ++i)
    {
      const float t = target[i] ? contact_tolerance : 0.f;
      if (f.holds (1.f, local[i], t + eps) || f.holds (-1.f, local[i], t + eps))
      {
        give[i] = 1;
        met = met || f.holds (1.f, local[i], t - eps) || f.holds (-1.f, local[i], t - eps);
      }
    }
    if (met)
      break;
  }
  std::vector<Eigen::Vector3f> points;
  std::vector<std::uint8_t> is_target;
  for (std::size_t i = 0; i < kept.size (); ++i)
    if (give[i])
    {
      points.push_back (index.cloud ().points[kept[i]]);
      is_target.push_back (target[i]);
    }
  return pcl_ge_test::checkPosture (g, pose, q_min, q_max, points, is_target, contact_tolerance);
}

float
closingGap (const pcl_ge_test::OracleGripper& g, const Eigen::Isometry3f& pose, float q,
            const std::vector<Eigen::Vector3f>& points)
{
  const Eigen::Isometry3f to_gripper = pose.inverse ();
  std::vector<Eigen::Vector3f> local;
  for (const auto& p : points)
  {
    const Eigen::Vector3f l = to_gripper * p;
    if (l.norm () < gripperReach (g) + 0.05f)
      local.push_back (l);
  }
  const int steps = std::max (1, static_cast<int> (std::ceil (q / 0.005f)));
  for (const float tol : {0.001f, 0.002f, 0.005f, 0.01f, 0.02f, 0.04f})
    for (int s = 0; s <= steps; ++s)
    {
      const FingersAt f (g, q * (1.f - static_cast<float> (s) / steps));
      for (const auto& p : local)
        if (f.holds (1.f, p, tol) || f.holds (-1.f, p, tol))
          return tol;
    }
  return -1.f;
}

SuccessVerdict
graspSuccess (const pcl_ge_test::OracleGripper& g, const TruthIndex& index, std::uint32_t target_id,
              const Eigen::Isometry3f& pose, float q, float standoff, float mu,
              const Eigen::Vector3f& target_shift)
{
  SuccessVerdict v;
  const float reach = gripperReach (g);
  std::vector<int> near;
  // every sample the approach path can reach, in the gripper frame of the final posture
  const Eigen::Vector3f mid = pose * Eigen::Vector3f (0.f, 0.f, -0.5f * standoff);
  index.radius (mid, reach + 0.5f * standoff + target_shift.norm (), near);
  const auto position = [&] (int k)
  {
    const Eigen::Vector3f& p = index.cloud ().points[k];
    return index.cloud ().ids[k] == target_id ? Eigen::Vector3f (p + target_shift) : p;
  };
  const Eigen::Isometry3f to_gripper = pose.inverse ();
  std::vector<Eigen::Vector3f> local;
  std::vector<int> source;
  local.reserve (near.size ());
  // only samples the gripper can hold along the way: within the solids' x extent
  const float half_x
    = std::max (0.5f * g.palm_size.x () + std::abs (g.palm_center.x ()), 0.5f * g.finger_width) + 0.003f;
  for (const int k : near)
  {
    const Eigen::Vector3f p = to_gripper * position (k);
    if (std::abs (p.x ()) > half_x)
      continue;
    local.push_back (p);
    source.push_back (k);
  }
  const FingersAt open (g, q);
  const auto holds = [&] (const Eigen::Vector3f& p)
  { return pcl_ge_test::palmHolds (g, p) || open.holds (1.f, p, 0.f) || open.holds (-1.f, p, 0.f); };
  // approach: the gripper at pose moved back by s along its z, s from standoff to 0
  const int steps = std::max (1, static_cast<int> (std::ceil (standoff / 0.002f)));
  v.approach_free = true;
  for (int s = steps; s >= 1 && v.approach_free; --s)
  {
    const float back = standoff * static_cast<float> (s) / steps;
    for (const auto& p : local)
      if (holds (p + Eigen::Vector3f (0.f, 0.f, back)))
      {
        v.approach_free = false;
        v.failure = "approach blocked";
        break;
      }
  }
  v.final_free = true;
  for (const auto& p : local)
    if (holds (p))
    {
      v.final_free = false;
      if (v.failure.empty ())
        v.failure = "final posture collides";
      break;
    }
  // closing: each finger alone until it holds a sample (2 mm tolerance: the sample spacing)
  const float tol = 0.002f;
  Eigen::Vector3f contact[2], normal[2];
  bool on_target[2] = {false, false}, met[2] = {false, false};
  const int close_steps = std::max (1, static_cast<int> (std::ceil (q / 0.005f)));
  for (int side = 0; side < 2; ++side)
  {
    const float sign = side == 0 ? 1.f : -1.f;
    // the finger sweeps only samples within its length of its base
    std::vector<std::size_t> swept;
    const float swing = g.finger_length + 0.5f * g.finger_thickness + tol;
    for (std::size_t i = 0; i < local.size (); ++i)
      if (std::abs (local[i].x ()) <= 0.5f * g.finger_width + tol
          && Eigen::Vector2f (sign * local[i].y () - g.finger_base, local[i].z ()).norm () <= swing)
        swept.push_back (i);
    for (int s = 0; s <= close_steps && !met[side]; ++s)
    {
      const FingersAt f (g, q * (1.f - static_cast<float> (s) / close_steps));
      Eigen::Vector3f sum_p = Eigen::Vector3f::Zero (), sum_n = Eigen::Vector3f::Zero ();
      int count = 0;
      bool other = false;
      for (const std::size_t i : swept)
        if (f.holds (sign, local[i], tol))
        {
          const int k = source[i];
          if (index.cloud ().ids[k] == target_id)
          {
            sum_p += position (k);
            sum_n += index.cloud ().normals[k];
            ++count;
          }
          else
            other = true;
        }
      if (count > 0 || other)
      {
        met[side] = true;
        on_target[side] = !other && count > 0;
        if (count > 0)
        {
          contact[side] = sum_p / static_cast<float> (count);
          normal[side] = sum_n.normalized ();
        }
      }
    }
  }
  v.two_contacts = on_target[0] && on_target[1];
  if (!v.two_contacts && v.failure.empty ())
    v.failure = !met[0] || !met[1] ? "a finger closes on nothing" : "a finger meets another surface first";
  if (v.two_contacts)
  {
    const Eigen::Vector3f line = contact[1] - contact[0];
    const float cos_cone = std::cos (std::atan (mu));
    if (line.norm () > 1e-4f && normal[0].allFinite () && normal[1].allFinite ())
    {
      const float c0 = std::clamp ((-normal[0]).dot (line.normalized ()), -1.f, 1.f);
      const float c1 = std::clamp ((-normal[1]).dot (-line.normalized ()), -1.f, 1.f);
      v.cone_angle = std::max (std::acos (c0), std::acos (c1));
    }
    v.in_cones = line.norm () > 1e-4f && normal[0].allFinite () && normal[1].allFinite ()
                 && (-normal[0]).dot (line.normalized ()) >= cos_cone
                 && (-normal[1]).dot (-line.normalized ()) >= cos_cone;
    if (!v.in_cones && v.failure.empty ())
      v.failure = "contact line outside a friction cone";
  }
  return v;
}

} // namespace pcl_ge_eval
