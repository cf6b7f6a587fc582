// The PCL idiom of the tsdf module: setInputCloud (cloud) deduces the point type from a Ptr or a
// ConstPtr, and the mesher and the raycaster take a volume however it is held. The expected
// values come from the same data fused the established way (explicit point type, shared
// pointer), and from the scene's geometry.
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>
#include <pcl_grasp_envelope/tsdf/surface_raycaster.h>
#include <pcl_grasp_envelope/tsdf/tsdf_mesher.h>

#include <pcl/PolygonMesh.h>
#include <pcl/point_types.h>

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "support/tsdf_scenes.h"

namespace
{

pcl::SparseTSDFVolume::Parameters
params ()
{
  pcl::SparseTSDFVolume::Parameters p;
  p.voxel_size = 0.01f;
  p.truncation_distance = 0.04f;
  return p;
}

// The sphere of radius 0.2 m at the origin seen from 1 m, fused from one frame; `deduced`
// passes the cloud without naming its point type, as a non-const Ptr or as a ConstPtr.
std::shared_ptr<pcl::SparseTSDFVolume>
fuseSphere (int how)
{
  const auto scene = pcl_ge_test::sphereScene (Eigen::Vector3f::Zero (), 0.2f);
  const pcl::CameraIntrinsics k = pcl_ge_test::smallCamera ();
  const Eigen::Isometry3f pose = pcl_ge_test::lookAt ({0.f, -1.f, 0.2f}, Eigen::Vector3f::Zero ());
  auto volume = std::make_shared<pcl::SparseTSDFVolume> (params ());
  volume->setIntrinsics (k);
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud = pcl_ge_test::renderScene (scene, k, pose);
  if (how == 0)
    volume->setInputCloud<pcl::PointXYZ> (pcl::PointCloud<pcl::PointXYZ>::ConstPtr (cloud));
  else if (how == 1)
    volume->setInputCloud (cloud); // Ptr, type deduced
  else
    volume->setInputCloud (pcl::PointCloud<pcl::PointXYZ>::ConstPtr (cloud)); // ConstPtr, deduced
  volume->setSensorPose (pose);
  EXPECT_TRUE (volume->integrate ());
  return volume;
}

} // namespace

TEST (TSDFPclIdiom, SetInputCloudDeducesThePointType)
{
  const auto reference = fuseSphere (0);
  ASSERT_GT (reference->numObservedVoxels (), 0u);
  for (int how : {1, 2})
  {
    const auto v = fuseSphere (how);
    EXPECT_EQ (v->numBlocks (), reference->numBlocks ());
    EXPECT_EQ (v->numObservedVoxels (), reference->numObservedVoxels ());
  }
}

TEST (TSDFPclIdiom, MesherAndRaycasterTakeAVolumeByReference)
{
  const auto volume = fuseSphere (0);
  pcl::TSDFMesher by_pointer, by_reference;
  by_pointer.setInputVolume (volume);
  by_reference.setInputVolume (*volume);
  by_pointer.update ();
  by_reference.update ();
  pcl::PolygonMesh a, b;
  by_pointer.getMesh (a);
  by_reference.getMesh (b);
  ASSERT_GT (a.polygons.size (), 0u);
  EXPECT_EQ (a.polygons.size (), b.polygons.size ());
  EXPECT_EQ (a.cloud.width * a.cloud.height, b.cloud.width * b.cloud.height);

  // The raycaster, given the volume by reference, sees the sphere where it is: the centre pixel
  // of a camera 1 m away on -y, looking at the origin, hits it 0.8 m away (within 1 voxel).
  pcl::SurfaceRaycaster raycaster;
  raycaster.setInputVolume (*volume);
  raycaster.update ();
  const pcl::CameraIntrinsics k = pcl_ge_test::smallCamera ();
  const Eigen::Isometry3f pose = pcl_ge_test::lookAt ({0.f, -1.f, 0.f}, Eigen::Vector3f::Zero ());
  std::vector<float> depth;
  raycaster.renderDepth (k, pose, depth);
  const int u = static_cast<int> (std::lround (k.cx)), v = static_cast<int> (std::lround (k.cy));
  ASSERT_EQ (depth.size (), static_cast<std::size_t> (k.width) * k.height);
  EXPECT_NEAR (depth[static_cast<std::size_t> (v) * k.width + u], 0.8f, 0.01f);
}
