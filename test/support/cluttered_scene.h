#pragma once
// Synthetic cluttered shelf-like scenes for the envelope tests and benchmarks (header-only so
// bench/ can use it without the test library).

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Geometry>

#include <cmath>
#include <random>
#include <vector>

namespace pcl_ge_test
{

/** Labels of the generated points. */
enum SceneLabel : std::uint32_t
{
  kBackground = 0, // shelf board, back wall, side wall, upper board
  kTarget = 1,     // the object to grasp (labels ≥ 2: other objects)
};

struct ClutteredScene
{
  pcl::PointCloud<pcl::PointXYZL>::Ptr cloud{new pcl::PointCloud<pcl::PointXYZL>};
  Eigen::Isometry3f primitive_pose = Eigen::Isometry3f::Identity (); // centred on the target, z up
  std::vector<int> target_indices;
};

namespace detail
{

inline void
addPoint (ClutteredScene& s, const Eigen::Vector3f& p, std::uint32_t label)
{
  pcl::PointXYZL q;
  q.x = p.x ();
  q.y = p.y ();
  q.z = p.z ();
  q.label = label;
  if (label == kTarget)
    s.target_indices.push_back (static_cast<int> (s.cloud->size ()));
  s.cloud->push_back (q);
}

// Points on the surface of a vertical cylinder (side and top), uniform at about `spacing`.
inline void
addCylinder (ClutteredScene& s, std::mt19937& rng, const Eigen::Vector3f& base, float radius, float height,
             std::uint32_t label, float spacing)
{
  std::uniform_real_distribution<float> u (0.f, 1.f);
  const int side = static_cast<int> (2.f * float (M_PI) * radius * height / (spacing * spacing));
  for (int i = 0; i < side; ++i)
  {
    const float a = 2.f * float (M_PI) * u (rng);
    addPoint (s, base + Eigen::Vector3f (radius * std::cos (a), radius * std::sin (a), height * u (rng)),
              label);
  }
  const int top = static_cast<int> (float (M_PI) * radius * radius / (spacing * spacing));
  for (int i = 0; i < top; ++i)
  {
    const float a = 2.f * float (M_PI) * u (rng), r = radius * std::sqrt (u (rng));
    addPoint (s, base + Eigen::Vector3f (r * std::cos (a), r * std::sin (a), height), label);
  }
}

// Points on the five visible faces of an axis-aligned box standing on z = base.z.
inline void
addBox (ClutteredScene& s, std::mt19937& rng, const Eigen::Vector3f& base, const Eigen::Vector3f& size,
        std::uint32_t label, float spacing)
{
  std::uniform_real_distribution<float> u (0.f, 1.f);
  const Eigen::Vector3f lo = base - Eigen::Vector3f (0.5f * size.x (), 0.5f * size.y (), 0.f);
  for (int face = 0; face < 5; ++face)
  {
    const int a = face < 2 ? 0 : (face < 4 ? 1 : 2); // fixed axis
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    const int n = static_cast<int> (size[b] * size[c] / (spacing * spacing));
    for (int i = 0; i < n; ++i)
    {
      Eigen::Vector3f p;
      p[a] = (face == 0 || face == 2) ? 0.f : size[a];
      if (face == 4)
        p[a] = size[a];
      p[b] = size[b] * u (rng);
      p[c] = size[c] * u (rng);
      addPoint (s, lo + p, label);
    }
  }
}

inline void
addRect (ClutteredScene& s, std::mt19937& rng, const Eigen::Vector3f& origin, const Eigen::Vector3f& e1,
         const Eigen::Vector3f& e2, float spacing)
{
  std::uniform_real_distribution<float> u (0.f, 1.f);
  const int n = static_cast<int> (e1.norm () * e2.norm () / (spacing * spacing));
  for (int i = 0; i < n; ++i)
    addPoint (s, origin + u (rng) * e1 + u (rng) * e2, kBackground);
}

} // namespace detail

/** A shelf compartment 0.9 m wide, 0.45 m deep, 0.4 m high (board at z = 0, back wall at
 * y = 0.45, a side wall, an upper board), a target bottle (r 3.5 cm, h 20 cm) and
 * `clutter` other objects (boxes and cans) placed around it at random; points about `spacing`
 * apart, a few NaN points mixed in. */
inline ClutteredScene
makeClutteredShelf (unsigned seed, int clutter = 6, float spacing = 0.004f, bool with_nans = true)
{
  std::mt19937 rng (seed);
  std::uniform_real_distribution<float> u (0.f, 1.f);
  ClutteredScene s;
  const float w = 0.9f, d = 0.45f, h = 0.4f;
  detail::addRect (s, rng, {-0.5f * w, 0.f, 0.f}, {w, 0.f, 0.f}, {0.f, d, 0.f}, spacing); // board
  detail::addRect (s, rng, {-0.5f * w, d, 0.f}, {w, 0.f, 0.f}, {0.f, 0.f, h}, spacing);   // back wall
  detail::addRect (s, rng, {-0.5f * w, 0.f, 0.f}, {0.f, d, 0.f}, {0.f, 0.f, h}, spacing); // side wall
  detail::addRect (s, rng, {-0.5f * w, 0.f, h}, {w, 0.f, 0.f}, {0.f, d, 0.f}, spacing);   // upper board
  const Eigen::Vector3f target_base (0.05f * (u (rng) - 0.5f), 0.2f + 0.05f * (u (rng) - 0.5f), 0.f);
  const float target_height = 0.2f;
  detail::addCylinder (s, rng, target_base, 0.035f, target_height, kTarget, spacing);
  for (int i = 0; i < clutter; ++i)
  {
    // Around the target, at least 9 cm away (centre to centre), inside the compartment.
    Eigen::Vector3f base;
    for (int tries = 0; tries < 100; ++tries)
    {
      const float a = 2.f * float (M_PI) * u (rng), r = 0.1f + 0.2f * u (rng);
      base = target_base + Eigen::Vector3f (r * std::cos (a), r * std::sin (a), 0.f);
      if (base.x () > -0.4f && base.x () < 0.42f && base.y () > 0.05f && base.y () < 0.4f)
        break;
    }
    const std::uint32_t label = 2 + static_cast<std::uint32_t> (i);
    if (i % 2 == 0)
      detail::addBox (
        s, rng, base,
        Eigen::Vector3f (0.04f + 0.06f * u (rng), 0.04f + 0.06f * u (rng), 0.08f + 0.15f * u (rng)), label,
        spacing);
    else
      detail::addCylinder (s, rng, base, 0.025f + 0.02f * u (rng), 0.08f + 0.15f * u (rng), label, spacing);
  }
  if (with_nans)
    for (int i = 0; i < 50; ++i)
    {
      pcl::PointXYZL q;
      q.x = q.y = q.z = std::numeric_limits<float>::quiet_NaN ();
      q.label = kBackground;
      s.cloud->push_back (q);
    }
  s.primitive_pose.translation () = target_base + Eigen::Vector3f (0.f, 0.f, 0.5f * target_height);
  s.cloud->width = static_cast<std::uint32_t> (s.cloud->size ());
  s.cloud->height = 1;
  s.cloud->is_dense = !with_nans;
  return s;
}

} // namespace pcl_ge_test
