#include "support/semantic_scenes.h"

#include <pcl_grasp_envelope/raycast/raycast_scene.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace
{

void
addBox (const Eigen::Vector3f& c, const Eigen::Vector3f& s, std::vector<Eigen::Vector3f>& v,
        std::vector<Eigen::Vector3i>& t)
{
  const int o = static_cast<int> (v.size ());
  for (int i = 0; i < 8; ++i)
    v.push_back (c
                 + 0.5f
                     * Eigen::Vector3f ((i & 1) ? s.x () : -s.x (), (i & 2) ? s.y () : -s.y (),
                                        (i & 4) ? s.z () : -s.z ()));
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& tri : f)
    t.emplace_back (o + tri[0], o + tri[1], o + tri[2]);
}

void
addCylinder (const Eigen::Vector3f& c, float r, float h, std::vector<Eigen::Vector3f>& v,
             std::vector<Eigen::Vector3i>& t)
{
  const int n = 256, o = static_cast<int> (v.size ());
  for (int i = 0; i < n; ++i)
  {
    const float a = 2.f * static_cast<float> (M_PI) * i / n;
    // Vertices a little outside the true radius so the chord error averages to ~zero.
    const float rr = 0.5f * r * (1.f + 1.f / std::cos (static_cast<float> (M_PI) / n));
    v.push_back (c + Eigen::Vector3f (rr * std::cos (a), rr * std::sin (a), -0.5f * h));
    v.push_back (c + Eigen::Vector3f (rr * std::cos (a), rr * std::sin (a), 0.5f * h));
  }
  v.push_back (c - Eigen::Vector3f (0, 0, 0.5f * h));
  v.push_back (c + Eigen::Vector3f (0, 0, 0.5f * h));
  const int bottom = o + 2 * n, top = bottom + 1;
  for (int i = 0; i < n; ++i)
  {
    const int a0 = o + 2 * i, a1 = a0 + 1, b0 = o + 2 * ((i + 1) % n), b1 = b0 + 1;
    t.emplace_back (a0, b0, a1);
    t.emplace_back (a1, b0, b1);
    t.emplace_back (bottom, b0, a0);
    t.emplace_back (top, a1, b1);
  }
}

void
addSphere (const Eigen::Vector3f& c, float r, std::vector<Eigen::Vector3f>& v,
           std::vector<Eigen::Vector3i>& t)
{
  const int nt = 96, np = 192, o = static_cast<int> (v.size ());
  for (int i = 0; i <= nt; ++i)
    for (int j = 0; j < np; ++j)
    {
      const float th = static_cast<float> (M_PI) * i / nt, ph = 2.f * static_cast<float> (M_PI) * j / np;
      v.push_back (
        c
        + r * Eigen::Vector3f (std::sin (th) * std::cos (ph), std::sin (th) * std::sin (ph), std::cos (th)));
    }
  for (int i = 0; i < nt; ++i)
    for (int j = 0; j < np; ++j)
    {
      const int a = o + i * np + j, b = o + i * np + (j + 1) % np, c2 = a + np, d = b + np;
      t.emplace_back (a, c2, b);
      t.emplace_back (b, c2, d);
    }
}

} // namespace

float
pcl_ge_test::SceneObject::distance (const Eigen::Vector3f& p) const
{
  const Eigen::Vector3f q = p - center;
  switch (kind)
  {
  case Kind::Box:
  {
    const Eigen::Vector3f d = q.cwiseAbs () - 0.5f * size;
    return d.cwiseMax (0.f).norm () + std::min (d.maxCoeff (), 0.f);
  }
  case Kind::Cylinder:
  {
    const Eigen::Vector2f d (q.head<2> ().norm () - size.x (), std::abs (q.z ()) - 0.5f * size.z ());
    return d.cwiseMax (0.f).norm () + std::min (d.maxCoeff (), 0.f);
  }
  case Kind::Sphere:
    return q.norm () - size.x ();
  }
  return std::numeric_limits<float>::infinity ();
}

int
pcl_ge_test::SemanticScene::nearest (const Eigen::Vector3f& p, float* distance) const
{
  int best = -1;
  float best_d = std::numeric_limits<float>::infinity ();
  for (std::size_t i = 0; i < objects.size (); ++i)
  {
    const float d = std::abs (objects[i].distance (p));
    if (d < best_d)
      best_d = d, best = static_cast<int> (i);
  }
  if (distance)
    *distance = best_d;
  return best;
}

pcl_ge_test::SemanticScene
pcl_ge_test::shelfScene ()
{
  using K = SceneObject::Kind;
  SemanticScene s;
  s.objects.push_back ({K::Box, 0, {0.f, 0.f, -0.01f}, {0.8f, 0.4f, 0.02f}});
  s.objects.push_back ({K::Cylinder, 1, {-0.22f, 0.02f, 0.06f}, {0.035f, 0.035f, 0.12f}});
  s.objects.push_back ({K::Cylinder, 2, {0.02f, 0.08f, 0.09f}, {0.03f, 0.03f, 0.18f}});
  s.objects.push_back ({K::Sphere, 3, {0.2f, -0.04f, 0.045f}, {0.045f, 0.045f, 0.045f}});
  s.objects.push_back ({K::Box, 4, {-0.06f, -0.1f, 0.05f}, {0.06f, 0.05f, 0.1f}});
  s.objects.push_back ({K::Box, 0, {0.f, 0.21f, 0.2f}, {0.8f, 0.02f, 0.44f}}); // back panel
  return s;
}

Eigen::Isometry3f
pcl_ge_test::lookAt (const Eigen::Vector3f& eye, const Eigen::Vector3f& target)
{
  const Eigen::Vector3f z = (target - eye).normalized ();
  Eigen::Vector3f x = z.cross (Eigen::Vector3f::UnitZ ());
  if (x.norm () < 1e-6f)
    x = Eigen::Vector3f::UnitX ();
  x.normalize ();
  const Eigen::Vector3f y = z.cross (x); // image y points down (−z side)
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();
  pose.linear ().col (0) = x;
  pose.linear ().col (1) = y;
  pose.linear ().col (2) = z;
  pose.translation () = eye;
  return pose;
}

std::vector<Eigen::Isometry3f>
pcl_ge_test::frontViews (int n, float distance, float height, float half_angle)
{
  std::vector<Eigen::Isometry3f> poses;
  const Eigen::Vector3f target (0.f, 0.f, 0.05f);
  for (int i = 0; i < n; ++i)
  {
    const float a = n == 1 ? 0.f : -half_angle + 2.f * half_angle * i / (n - 1);
    const Eigen::Vector3f eye
      = target + Eigen::Vector3f (distance * std::sin (a), -distance * std::cos (a), height);
    poses.push_back (lookAt (eye, target));
  }
  return poses;
}

pcl::PointCloud<pcl::PointXYZL>::Ptr
pcl_ge_test::renderLabelled (const SemanticScene& scene, const pcl::CameraIntrinsics& k,
                             const Eigen::Isometry3f& camera_to_map, float sigma, unsigned seed)
{
  pcl::RaycastScene raycast;
  for (const auto& o : scene.objects)
  {
    std::vector<Eigen::Vector3f> v;
    std::vector<Eigen::Vector3i> t;
    if (o.kind == SceneObject::Kind::Box)
      addBox (o.center, o.size, v, t);
    else if (o.kind == SceneObject::Kind::Cylinder)
      addCylinder (o.center, o.size.x (), o.size.z (), v, t);
    else
      addSphere (o.center, o.size.x (), v, t);
    raycast.addMesh (v, t, o.label);
  }
  raycast.commit ();
  std::vector<pcl::RaycastScene::Hit> hits;
  raycast.castCamera (k, camera_to_map, hits);
  std::mt19937 rng (seed);
  std::normal_distribution<float> noise (0.f, std::max (sigma, 1e-9f));
  pcl::PointCloud<pcl::PointXYZL>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZL> (k.width, k.height));
  const float nan = std::numeric_limits<float>::quiet_NaN ();
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u)
    {
      const pcl::RaycastScene::Hit& h = hits[static_cast<std::size_t> (v) * k.width + u];
      pcl::PointXYZL& p = cloud->at (u, v);
      if (!h.hit ())
      {
        p.x = p.y = p.z = nan;
        p.label = 0;
        continue;
      }
      const float z = h.t + (sigma > 0.f ? noise (rng) : 0.f);
      const Eigen::Vector3f c = k.backProject (static_cast<float> (u), static_cast<float> (v), z);
      p.x = c.x ();
      p.y = c.y ();
      p.z = c.z ();
      p.label = h.user_id;
    }
  return cloud;
}
