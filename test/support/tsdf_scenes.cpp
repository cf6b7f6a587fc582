#include "support/tsdf_scenes.h"

#include <pcl_grasp_envelope/raycast/raycast_scene.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace pcl_ge_test
{

namespace
{

constexpr float kPi = 3.14159265358979f;

// Distance of a 2-D point to a segment.
float
segmentDistance (const Eigen::Vector2f& p, const Eigen::Vector2f& a, const Eigen::Vector2f& b)
{
  const Eigen::Vector2f ab = b - a;
  const float t = std::clamp ((p - a).dot (ab) / ab.squaredNorm (), 0.f, 1.f);
  return (p - (a + t * ab)).norm ();
}

// Surface of revolution around the z axis through (cx, cy) of a polyline profile (r, z),
// with `segments` angular steps; profile runs so that the outward side is on its right.
void
revolve (const std::vector<Eigen::Vector2f>& profile, const Eigen::Vector2f& axis, int segments,
         std::vector<Eigen::Vector3f>& v, std::vector<Eigen::Vector3i>& t)
{
  const int base = static_cast<int> (v.size ());
  const int np = static_cast<int> (profile.size ());
  for (int s = 0; s < segments; ++s)
  {
    const float a = 2.f * kPi * s / segments;
    for (const auto& rz : profile)
      v.emplace_back (axis.x () + rz.x () * std::cos (a), axis.y () + rz.x () * std::sin (a), rz.y ());
  }
  for (int s = 0; s < segments; ++s)
  {
    const int s1 = (s + 1) % segments;
    for (int i = 0; i + 1 < np; ++i)
    {
      const int a = base + s * np + i, b = base + s * np + i + 1, c = base + s1 * np + i,
                d = base + s1 * np + i + 1;
      t.emplace_back (a, c, b);
      t.emplace_back (b, c, d);
    }
  }
}

} // namespace

AnalyticScene
planeScene (float size, float height)
{
  AnalyticScene s;
  s.name = "plane";
  const float h = 0.5f * size;
  s.vertices = {{-h, -h, height}, {h, -h, height}, {h, h, height}, {-h, h, height}};
  s.triangles = {{0, 1, 2}, {0, 2, 3}};
  s.distance = [height] (const Eigen::Vector3f& p) { return std::abs (p.z () - height); };
  s.center = Eigen::Vector3f (0, 0, height);
  return s;
}

AnalyticScene
sphereScene (const Eigen::Vector3f& c, float radius)
{
  AnalyticScene s;
  s.name = "sphere";
  std::vector<Eigen::Vector2f> profile;
  const int rings = 200;
  for (int i = 0; i <= rings; ++i)
  {
    const float th = kPi * i / rings; // from the bottom pole to the top
    profile.emplace_back (radius * std::sin (th), c.z () - radius * std::cos (th));
  }
  revolve (profile, c.head<2> (), 400, s.vertices, s.triangles);
  s.distance = [c, radius] (const Eigen::Vector3f& p) { return std::abs ((p - c).norm () - radius); };
  s.center = c;
  return s;
}

AnalyticScene
boxScene (const Eigen::Vector3f& c, const Eigen::Vector3f& size)
{
  AnalyticScene s;
  s.name = "box";
  const Eigen::Vector3f h = 0.5f * size;
  for (int i = 0; i < 8; ++i)
    s.vertices.push_back (
      c
      + Eigen::Vector3f ((i & 1) ? h.x () : -h.x (), (i & 2) ? h.y () : -h.y (), (i & 4) ? h.z () : -h.z ()));
  s.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  s.distance = [c, h] (const Eigen::Vector3f& p)
  {
    const Eigen::Vector3f q = (p - c).cwiseAbs () - h;
    const float outside = q.cwiseMax (0.f).norm ();
    const float inside = std::min (q.maxCoeff (), 0.f);
    return std::abs (outside + inside);
  };
  s.center = c;
  return s;
}

AnalyticScene
cupScene (const Eigen::Vector2f& axis, float outer, float height, float wall)
{
  AnalyticScene s;
  s.name = "cup";
  const float inner = outer - wall;
  // Profile (r, z) of the cup's section, outward on the right when walking it.
  std::vector<Eigen::Vector2f> profile
    = {{0.f, 0.f}, {outer, 0.f}, {outer, height}, {inner, height}, {inner, wall}, {0.f, wall}};
  // Subdivide long segments so the revolved mesh stays fine.
  std::vector<Eigen::Vector2f> fine;
  for (std::size_t i = 0; i + 1 < profile.size (); ++i)
  {
    const int n = std::max (1, static_cast<int> (std::ceil ((profile[i + 1] - profile[i]).norm () / 0.005f)));
    for (int k = 0; k < n; ++k)
      fine.push_back (profile[i] + (profile[i + 1] - profile[i]) * (static_cast<float> (k) / n));
  }
  fine.push_back (profile.back ());
  revolve (fine, axis, 360, s.vertices, s.triangles);
  // Exact distance: rotational symmetry reduces it to the 2-D distance to the profile
  // (the axis segment is interior and excluded).
  s.distance = [profile, axis] (const Eigen::Vector3f& p)
  {
    const Eigen::Vector2f rz ((p.head<2> () - axis).norm (), p.z ());
    float d = std::numeric_limits<float>::infinity ();
    for (std::size_t i = 0; i + 1 < profile.size (); ++i)
      d = std::min (d, segmentDistance (rz, profile[i], profile[i + 1]));
    return d;
  };
  s.center = Eigen::Vector3f (axis.x (), axis.y (), 0.5f * height);
  return s;
}

Eigen::Isometry3f
lookAt (const Eigen::Vector3f& eye, const Eigen::Vector3f& target, const Eigen::Vector3f& up)
{
  const Eigen::Vector3f z = (target - eye).normalized ();
  Eigen::Vector3f x = z.cross (-up);
  if (x.norm () < 1e-4f)
    x = z.unitOrthogonal ();
  x.normalize ();
  const Eigen::Vector3f y = z.cross (x);
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();
  pose.linear ().col (0) = x;
  pose.linear ().col (1) = y;
  pose.linear ().col (2) = z;
  pose.translation () = eye;
  return pose;
}

std::vector<Eigen::Isometry3f>
posesAround (const Eigen::Vector3f& target, float radius, float height, int n, float phase)
{
  std::vector<Eigen::Isometry3f> poses;
  for (int i = 0; i < n; ++i)
  {
    const float a = phase + 2.f * kPi * i / n;
    poses.push_back (
      lookAt (target + Eigen::Vector3f (radius * std::cos (a), radius * std::sin (a), height), target));
  }
  return poses;
}

pcl::PointCloud<pcl::PointXYZ>::Ptr
renderScene (const AnalyticScene& scene, const pcl::CameraIntrinsics& k, const Eigen::Isometry3f& pose)
{
  pcl::RaycastScene rs;
  rs.addMesh (scene.vertices, scene.triangles);
  rs.commit ();
  std::vector<pcl::RaycastScene::Hit> hits;
  rs.castCamera (k, pose, hits);
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZ> (k.width, k.height));
  cloud->is_dense = false;
  const float nan = std::numeric_limits<float>::quiet_NaN ();
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u)
    {
      const pcl::RaycastScene::Hit& h = hits[static_cast<std::size_t> (v) * k.width + u];
      pcl::PointXYZ& p = (*cloud) (u, v);
      if (!h.hit ())
      {
        p.x = p.y = p.z = nan;
        continue;
      }
      p.getVector3fMap () = k.backProject (static_cast<float> (u), static_cast<float> (v), h.t);
    }
  return cloud;
}

pcl::CameraIntrinsics
smallCamera ()
{
  return {140.f, 140.f, 79.5f, 59.5f, 160, 120};
}

} // namespace pcl_ge_test
