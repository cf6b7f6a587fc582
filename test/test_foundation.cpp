// Shared building blocks: camera intrinsics, pose checks, Embree ray casting.
#include <pcl_grasp_envelope/camera_intrinsics.h>
#include <pcl_grasp_envelope/occupancy_source.h>
#include <pcl_grasp_envelope/pose_utils.h>
#include <pcl_grasp_envelope/raycast_scene.h>

#include <pcl/exceptions.h>
#include <pcl/point_types.h>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace {

// A wall at z = 1 m seen by the camera, as an organized cloud.
pcl::PointCloud<pcl::PointXYZ>
renderWall (const pcl::CameraIntrinsics& k, float z)
{
  pcl::PointCloud<pcl::PointXYZ> cloud (k.width, k.height);
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u)
    {
      const Eigen::Vector3f p = k.backProject (static_cast<float> (u), static_cast<float> (v), z);
      cloud (u, v) = pcl::PointXYZ (p.x (), p.y (), p.z ());
    }
  return cloud;
}

// Unit cube [-0.5, 0.5]^3 as 12 triangles, outward winding.
void
cube (std::vector<Eigen::Vector3f>& v, std::vector<Eigen::Vector3i>& t, const Eigen::Vector3f& c, float s)
{
  v.clear ();
  for (int i = 0; i < 8; ++i)
    v.push_back (c + s * Eigen::Vector3f ((i & 1) ? 0.5f : -0.5f, (i & 2) ? 0.5f : -0.5f, (i & 4) ? 0.5f : -0.5f));
  t = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
       {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
}

} // namespace

TEST (CameraIntrinsics, EstimatedFromOrganizedCloudRecoversTruth)
{
  const pcl::CameraIntrinsics truth (585.f, 580.f, 320.f, 241.f, 640, 480);
  auto cloud = renderWall (truth, 1.2f);
  // Holes must not matter.
  for (std::size_t i = 0; i < cloud.size (); i += 7)
    cloud[i].x = cloud[i].y = cloud[i].z = std::numeric_limits<float>::quiet_NaN ();
  pcl::CameraIntrinsics k;
  std::string why;
  float rms = -1.f;
  ASSERT_TRUE (pcl::estimateIntrinsicsFromOrganizedCloud (cloud, k, &why, &rms)) << why;
  EXPECT_NEAR (k.fx, truth.fx, 1e-2f);
  EXPECT_NEAR (k.fy, truth.fy, 1e-2f);
  EXPECT_NEAR (k.cx, truth.cx, 1e-2f);
  EXPECT_NEAR (k.cy, truth.cy, 1e-2f);
  EXPECT_EQ (k.width, 640);
  EXPECT_EQ (k.height, 480);
  EXPECT_LT (rms, 1e-2f);
}

TEST (CameraIntrinsics, UnorganizedOrEmptyCloudIsRefusedWithReason)
{
  pcl::PointCloud<pcl::PointXYZ> cloud;
  pcl::CameraIntrinsics k;
  std::string why;
  EXPECT_FALSE (pcl::estimateIntrinsicsFromOrganizedCloud (cloud, k, &why));
  EXPECT_NE (why.find ("empty"), std::string::npos);
  cloud.resize (100);
  EXPECT_FALSE (pcl::estimateIntrinsicsFromOrganizedCloud (cloud, k, &why));
  EXPECT_NE (why.find ("not organized"), std::string::npos);
  pcl::PointCloud<pcl::PointXYZ> nan_cloud (64, 48);
  for (auto& p : nan_cloud)
    p.x = p.y = p.z = std::numeric_limits<float>::quiet_NaN ();
  EXPECT_FALSE (pcl::estimateIntrinsicsFromOrganizedCloud (nan_cloud, k, &why));
  EXPECT_NE (why.find ("too few"), std::string::npos);
}

TEST (CameraIntrinsics, ValidityAndProjectionRoundTrip)
{
  std::string why;
  EXPECT_FALSE (pcl::CameraIntrinsics (0.f, 525.f, 320.f, 240.f, 640, 480).isValid (&why));
  EXPECT_NE (why.find ("focal"), std::string::npos);
  EXPECT_FALSE (pcl::CameraIntrinsics (525.f, 525.f, 320.f, 240.f, 0, 480).isValid (&why));
  const auto k = pcl::CameraIntrinsics::primeSenseDefault ();
  ASSERT_TRUE (k.isValid ());
  float u, v;
  ASSERT_TRUE (k.project (k.backProject (100.f, 50.f, 2.f), u, v));
  EXPECT_NEAR (u, 100.f, 1e-3f);
  EXPECT_NEAR (v, 50.f, 1e-3f);
  EXPECT_FALSE (k.project (Eigen::Vector3f (0.f, 0.f, -1.f), u, v));
  const auto half = k.scaled (0.5f);
  EXPECT_EQ (half.width, 320);
  EXPECT_NEAR (half.cx, 159.5f, 1e-4f);
}

TEST (PoseUtils, RigidTransformsAreRecognized)
{
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();
  pose.rotate (Eigen::AngleAxisf (0.7f, Eigen::Vector3f (1, 2, 3).normalized ()));
  pose.translation () << 1, -2, 0.5;
  EXPECT_TRUE (pcl::isRigidTransform (pose));
  std::string why;
  Eigen::Matrix4f scaled = pose.matrix ();
  scaled.topLeftCorner<3, 3> () *= 1.1f;
  EXPECT_FALSE (pcl::isRigidTransform (scaled, 1e-3f, &why));
  EXPECT_NE (why.find ("orthonormal"), std::string::npos);
  Eigen::Matrix4f mirrored = Eigen::Matrix4f::Identity ();
  mirrored (0, 0) = -1.f;
  EXPECT_FALSE (pcl::isRigidTransform (mirrored, 1e-3f, &why));
  EXPECT_NE (why.find ("reflection"), std::string::npos);
  Eigen::Matrix4f nan = Eigen::Matrix4f::Identity ();
  nan (1, 3) = std::nanf ("");
  EXPECT_FALSE (pcl::isRigidTransform (nan, 1e-3f, &why));
}

TEST (PoseUtils, VectorRoundTripKeepsPose)
{
  std::mt19937 rng (7);
  std::uniform_real_distribution<float> u (-1.f, 1.f);
  for (int i = 0; i < 100; ++i)
  {
    Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();
    pose.linear () = Eigen::Quaternionf (u (rng), u (rng), u (rng), u (rng)).normalized ().toRotationMatrix ();
    pose.translation () << u (rng), u (rng), u (rng);
    const auto v = pcl::poseToVector (pose);
    EXPECT_GE (v[6], 0.f);
    Eigen::Isometry3f back;
    ASSERT_TRUE (pcl::poseFromVector (v, back));
    EXPECT_TRUE (back.isApprox (pose, 1e-4f));
  }
  Eigen::Isometry3f p;
  std::string why;
  EXPECT_FALSE (pcl::poseFromVector ({0, 0, 0, 0, 0, 0, 0}, p, &why));
  EXPECT_NE (why.find ("norm"), std::string::npos);
}

TEST (RaycastScene, CameraSeesCubeAtTheRightDepth)
{
  pcl::RaycastScene scene;
  std::vector<Eigen::Vector3f> v;
  std::vector<Eigen::Vector3i> t;
  cube (v, t, Eigen::Vector3f (0.f, 0.f, 2.f), 0.4f);
  scene.addMesh (v, t, 42);
  scene.commit ();
  const pcl::CameraIntrinsics k (100.f, 100.f, 31.5f, 23.5f, 64, 48);
  std::vector<pcl::RayHit> hits;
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
  std::vector<pcl::Ray> rays (1);
  std::vector<pcl::RayHit> hits;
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
  std::vector<pcl::RayHit> hits;
  EXPECT_THROW (scene.castRays ({pcl::Ray ()}, hits), pcl::PCLException);  // not committed
  scene.commit ();
  EXPECT_THROW (scene.castCamera (pcl::CameraIntrinsics (), Eigen::Isometry3f::Identity (), hits),
                pcl::BadArgumentException);
}

TEST (OccupancySource, LabelsHaveNames)
{
  EXPECT_STREQ (pcl::toString (pcl::CellLabel::Target), "target");
  EXPECT_STREQ (pcl::toString (pcl::CellLabel::Unknown), "unknown");
  EXPECT_STREQ (pcl::toString (pcl::CellLabel::OtherObject), "other");
}
