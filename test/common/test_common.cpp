#include <pcl_grasp_envelope/common/camera_intrinsics.h>
#include <pcl_grasp_envelope/common/occupancy_source.h>
#include <pcl_grasp_envelope/common/pose_utils.h>

#include <pcl/exceptions.h>
#include <pcl/point_types.h>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace
{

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
    pose.linear ()
      = Eigen::Quaternionf (u (rng), u (rng), u (rng), u (rng)).normalized ().toRotationMatrix ();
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

TEST (OccupancySource, LabelsHaveNames)
{
  EXPECT_STREQ (pcl::cellLabelName (pcl::CellLabel::TARGET), "target");
  EXPECT_STREQ (pcl::cellLabelName (pcl::CellLabel::UNKNOWN), "unknown");
  EXPECT_STREQ (pcl::cellLabelName (pcl::CellLabel::OTHER_OBJECT), "other");
}
