#include <pcl_grasp_envelope/common/camera_intrinsics.h>
#include <pcl_grasp_envelope/raycast/raycast_scene.h>

#include <pcl/exceptions.h>

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace
{

// Unit cube [-0.5, 0.5]^3 as 12 triangles, outward winding.
void
cube (std::vector<Eigen::Vector3f>& v, std::vector<Eigen::Vector3i>& t, const Eigen::Vector3f& c, float s)
{
  v.clear ();
  for (int i = 0; i < 8; ++i)
    v.push_back (
      c + s * Eigen::Vector3f ((i & 1) ? 0.5f : -0.5f, (i & 2) ? 0.5f : -0.5f, (i & 4) ? 0.5f : -0.5f));
  t = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
       {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
}

} // namespace

TEST (RaycastScene, CameraSeesCubeAtTheRightDepth)
{
  pcl::RaycastScene scene;
  std::vector<Eigen::Vector3f> v;
  std::vector<Eigen::Vector3i> t;
  cube (v, t, Eigen::Vector3f (0.f, 0.f, 2.f), 0.4f);
  scene.addMesh (v, t, 42);
  scene.commit ();
  const pcl::CameraIntrinsics k (100.f, 100.f, 31.5f, 23.5f, 64, 48);
  std::vector<pcl::RaycastScene::Hit> hits;
  scene.castCamera (k, Eigen::Isometry3f::Identity (), hits);
  ASSERT_EQ (hits.size (), 64u * 48u);
  // Centre pixel region hits the front face at z = 1.8 with normal -z.
  const auto& centre = hits[24 * 64 + 32];
  ASSERT_TRUE (centre.hit ());
  EXPECT_NEAR (centre.t, 1.8f, 1e-5f);
  EXPECT_EQ (centre.user_id, 42u);
  EXPECT_NEAR (centre.normal.z (), -1.f, 1e-5f);
  // The cube spans |x| ≤ 0.2 at z = 1.8: u within 31.5 ± 100·0.2/1.8 ≈ ±11 pixels.
  std::size_t hit_count = 0;
  for (const auto& h : hits)
    hit_count += h.hit ();
  EXPECT_NEAR (static_cast<double> (hit_count), 22.0 * 22.0, 60.0);
  EXPECT_FALSE (hits[0].hit ());
}

TEST (RaycastScene, RemovedMeshIsNotHit)
{
  pcl::RaycastScene scene;
  std::vector<Eigen::Vector3f> v;
  std::vector<Eigen::Vector3i> t;
  cube (v, t, Eigen::Vector3f (0.f, 0.f, 2.f), 0.4f);
  const auto near_id = scene.addMesh (v, t, 1);
  cube (v, t, Eigen::Vector3f (0.f, 0.f, 4.f), 0.4f);
  scene.addMesh (v, t, 2);
  scene.commit ();
  std::vector<pcl::RaycastScene::Ray> rays (1);
  std::vector<pcl::RaycastScene::Hit> hits;
  scene.castRays (rays, hits);
  EXPECT_EQ (hits[0].user_id, 1u);
  scene.removeMesh (near_id);
  scene.commit ();
  scene.castRays (rays, hits);
  EXPECT_EQ (hits[0].user_id, 2u);
  EXPECT_NEAR (hits[0].t, 3.8f, 1e-5f);
  EXPECT_EQ (scene.numMeshes (), 1u);
}

TEST (RaycastScene, BadInputIsAnError)
{
  pcl::RaycastScene scene;
  std::vector<Eigen::Vector3f> v (3, Eigen::Vector3f::Zero ());
  EXPECT_THROW (scene.addMesh (v, {{0, 1, 3}}), pcl::BadArgumentException);
  std::vector<pcl::RaycastScene::Hit> hits;
  EXPECT_THROW (scene.castRays ({pcl::RaycastScene::Ray ()}, hits), pcl::PCLException); // not committed
  scene.commit ();
  EXPECT_THROW (scene.castCamera (pcl::CameraIntrinsics (), Eigen::Isometry3f::Identity (), hits),
                pcl::BadArgumentException);
}
