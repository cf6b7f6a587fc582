// ProjectiveFrame: validation (sizes, intrinsics, pose), building from organized clouds, and the
// one input path it gives SparseTSDFVolume (the setters and integrate(frame) fuse the same).
#include <pcl_grasp_envelope/tsdf/projective_frame.h>
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>

#include <pcl/common/io.h>
#include <pcl/point_types.h>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "support/tsdf_scenes.h"

namespace
{

const pcl::CameraIntrinsics kCamera = pcl_ge_test::smallCamera ();

// A plane seen from above: a valid frame of the small camera.
pcl::ProjectiveFrame
planeFrame ()
{
  const Eigen::Isometry3f pose = pcl_ge_test::lookAt ({0.3f, 0.f, 1.0f}, {0.f, 0.f, 0.f});
  pcl::ProjectiveFrame frame;
  EXPECT_TRUE (pcl::ProjectiveFrame::fromOrganizedCloud (
    *pcl_ge_test::renderScene (pcl_ge_test::planeScene (3.f, 0.f), kCamera, pose), frame));
  frame.intrinsics = kCamera;
  frame.camera_to_map = pose;
  return frame;
}

// Expects \a frame to be refused with an error containing \a reason.
void
expectInvalid (const pcl::ProjectiveFrame& frame, const std::string& reason)
{
  std::string error;
  EXPECT_FALSE (frame.isValid (&error)) << "expected: " << reason;
  EXPECT_NE (error.find (reason), std::string::npos) << error;
  EXPECT_FALSE (frame.isValid ()) << "without an error string too";
}

bool
sameVoxels (const pcl::SparseTSDFVolume& a, const pcl::SparseTSDFVolume& b)
{
  if (a.numBlocks () != b.numBlocks () || a.numFreeBlocks () != b.numFreeBlocks ())
    return false;
  for (const auto& idx : a.getBlockIndices ())
  {
    const pcl::TSDFBlock* ba = a.findBlock (idx);
    const pcl::TSDFBlock* bb = b.findBlock (idx);
    if (!bb || ba->rgb != bb->rgb)
      return false;
    for (int i = 0; i < pcl::TSDFBlock::kVoxels; ++i)
      if (ba->sdf[i] != bb->sdf[i] || ba->weight[i] != bb->weight[i])
        return false;
  }
  return true;
}

} // namespace

TEST (ProjectiveFrame, AValidFrameIsAccepted)
{
  const pcl::ProjectiveFrame frame = planeFrame ();
  std::string error = "untouched";
  EXPECT_TRUE (frame.isValid (&error));
  EXPECT_EQ (error, "untouched");
  EXPECT_EQ (frame.numPixels (), static_cast<std::size_t> (kCamera.width) * kCamera.height);
  // Optional channels of the right size are fine.
  pcl::ProjectiveFrame full = frame;
  full.rgb.assign (3 * frame.numPixels (), 7);
  full.carve_only.assign (frame.numPixels (), 0);
  full.labels.assign (frame.numPixels (), 1);
  EXPECT_TRUE (full.isValid (&error)) << error;
}

TEST (ProjectiveFrame, WrongSizesAreRefusedWithTheirSize)
{
  const pcl::ProjectiveFrame good = planeFrame ();
  const std::size_t n = good.numPixels ();

  pcl::ProjectiveFrame f = good;
  f.width = 0;
  expectInvalid (f, "frame size 0 × " + std::to_string (good.height) + " is not positive");
  f = good;
  f.height = -3;
  expectInvalid (f, "is not positive");
  EXPECT_EQ (f.numPixels (), 0u);

  f = good;
  f.depth.pop_back ();
  expectInvalid (f, "depth image has " + std::to_string (n - 1) + " pixels");
  f = good;
  f.rgb.assign (n, 0); // one byte per pixel instead of three
  expectInvalid (f, "RGB image has " + std::to_string (n) + " bytes");
  f = good;
  f.carve_only.assign (n + 1, 0);
  expectInvalid (f, "carve-only mask has " + std::to_string (n + 1) + " entries");
  f = good;
  f.labels.assign (n / 2, 0);
  expectInvalid (f, "label image has " + std::to_string (n / 2) + " labels");
}

TEST (ProjectiveFrame, BadIntrinsicsAreRefused)
{
  const pcl::ProjectiveFrame good = planeFrame ();
  pcl::ProjectiveFrame f = good;
  f.intrinsics = pcl::CameraIntrinsics ();
  expectInvalid (f, "invalid intrinsics");
  f.intrinsics = kCamera;
  f.intrinsics.fx = std::numeric_limits<float>::quiet_NaN ();
  expectInvalid (f, "invalid intrinsics");
  f.intrinsics = kCamera;
  f.intrinsics.fy = -1.f;
  expectInvalid (f, "invalid intrinsics");
  // Valid intrinsics of another image size.
  f.intrinsics = kCamera.scaled (2.f);
  expectInvalid (f, "intrinsics are for " + std::to_string (f.intrinsics.width) + " × "
                      + std::to_string (f.intrinsics.height) + " but the input is "
                      + std::to_string (good.width) + " × " + std::to_string (good.height));
}

TEST (ProjectiveFrame, NonRigidPosesAreRefused)
{
  pcl::ProjectiveFrame f = planeFrame ();
  f.camera_to_map.linear () *= 1.1f; // a scale
  expectInvalid (f, "sensor pose is not rigid");
  f = planeFrame ();
  f.camera_to_map.linear () (0, 1) += 0.2f; // a shear
  expectInvalid (f, "sensor pose is not rigid");
  f = planeFrame ();
  f.camera_to_map.translation ().x () = std::numeric_limits<float>::infinity ();
  expectInvalid (f, "sensor pose is not rigid");
  f = planeFrame ();
  f.camera_to_map.matrix ().row (3) << 0.f, 0.f, 0.1f, 1.f; // not affine
  expectInvalid (f, "sensor pose is not rigid");
}

TEST (ProjectiveFrame, BuildsFromOrganizedCloudsOfAnyPointType)
{
  pcl::PointCloud<pcl::PointXYZRGBL> cloud (4, 3);
  for (std::size_t i = 0; i < cloud.size (); ++i)
  {
    cloud[i].x = 0.1f * static_cast<float> (i);
    cloud[i].y = 0.f;
    cloud[i].z = 1.f + static_cast<float> (i);
    cloud[i].r = static_cast<std::uint8_t> (i);
    cloud[i].g = 100;
    cloud[i].b = 200;
    cloud[i].label = static_cast<std::uint32_t> (10 + i);
  }
  cloud[5].z = std::numeric_limits<float>::quiet_NaN ();
  cloud[6].x = std::numeric_limits<float>::infinity (); // a point that is not finite has no depth

  pcl::ProjectiveFrame frame;
  frame.intrinsics = pcl::CameraIntrinsics (5.f, 5.f, 1.5f, 1.f, 4, 3);
  frame.carve_only.assign (12, 1);
  ASSERT_TRUE (pcl::ProjectiveFrame::fromOrganizedCloud (cloud, frame));
  EXPECT_EQ (frame.width, 4);
  EXPECT_EQ (frame.height, 3);
  ASSERT_EQ (frame.depth.size (), 12u);
  ASSERT_EQ (frame.rgb.size (), 36u);
  ASSERT_EQ (frame.labels.size (), 12u);
  for (std::size_t i = 0; i < 12; ++i)
  {
    if (i == 5 || i == 6)
      EXPECT_TRUE (std::isnan (frame.depth[i])) << i;
    else
      EXPECT_EQ (frame.depth[i], 1.f + static_cast<float> (i)) << i;
    EXPECT_EQ (frame.rgb[3 * i], i);
    EXPECT_EQ (frame.rgb[3 * i + 1], 100);
    EXPECT_EQ (frame.rgb[3 * i + 2], 200);
    EXPECT_EQ (frame.labels[i], 10 + i);
  }
  // Intrinsics and carve-only mask are the caller's: left as they were.
  EXPECT_EQ (frame.intrinsics.fx, 5.f);
  EXPECT_EQ (frame.carve_only.size (), 12u);
  EXPECT_TRUE (frame.isValid ());

  // Only the channels asked for; a point type without color or label gives none.
  ASSERT_TRUE (pcl::ProjectiveFrame::fromOrganizedCloud (cloud, frame, pcl::ProjectiveFrame::LABELS));
  EXPECT_TRUE (frame.rgb.empty ());
  EXPECT_EQ (frame.labels.size (), 12u);
  ASSERT_TRUE (pcl::ProjectiveFrame::fromOrganizedCloud (cloud, frame, pcl::ProjectiveFrame::DEPTH_ONLY));
  EXPECT_TRUE (frame.rgb.empty ());
  EXPECT_TRUE (frame.labels.empty ());
  pcl::PointCloud<pcl::PointXYZ> xyz;
  pcl::copyPointCloud (cloud, xyz);
  ASSERT_TRUE (pcl::ProjectiveFrame::fromOrganizedCloud (xyz, frame));
  EXPECT_TRUE (frame.rgb.empty ());
  EXPECT_TRUE (frame.labels.empty ());
  EXPECT_EQ (frame.depth[3], 4.f);

  // An unorganized cloud is refused, and the frame stays as it was.
  pcl::PointCloud<pcl::PointXYZ> flat = xyz;
  flat.width = static_cast<std::uint32_t> (flat.size ());
  flat.height = 1;
  frame.width = 99;
  std::string error;
  EXPECT_FALSE (
    pcl::ProjectiveFrame::fromOrganizedCloud (flat, frame, pcl::ProjectiveFrame::ALL_CHANNELS, &error));
  EXPECT_NE (error.find ("not organized (12 × 1)"), std::string::npos) << error;
  EXPECT_EQ (frame.width, 99);
}

TEST (ProjectiveFrame, VolumeRefusesAnInvalidFrameAndSaysWhy)
{
  pcl::SparseTSDFVolume::Parameters p;
  p.voxel_size = 0.02f;
  p.truncation_distance = 0.08f;
  pcl::SparseTSDFVolume volume (p);
  pcl::ProjectiveFrame frame = planeFrame ();
  frame.depth.resize (10);
  EXPECT_FALSE (volume.integrate (frame));
  EXPECT_NE (volume.getLastError ().find ("depth image has 10 pixels"), std::string::npos)
    << volume.getLastError ();
  frame = planeFrame ();
  frame.camera_to_map.linear () *= 2.f;
  EXPECT_FALSE (volume.integrate (frame));
  EXPECT_NE (volume.getLastError ().find ("not rigid"), std::string::npos) << volume.getLastError ();
  frame = planeFrame ();
  for (float& d : frame.depth)
    d = 10.f; // beyond max_depth
  EXPECT_FALSE (volume.integrate (frame));
  EXPECT_NE (volume.getLastError ().find ("no valid depth"), std::string::npos) << volume.getLastError ();
  EXPECT_EQ (volume.numBlocks (), 0u);
  EXPECT_EQ (volume.modificationCount (), 0u);
  EXPECT_TRUE (volume.integrate (planeFrame ()));
  EXPECT_TRUE (volume.getLastError ().empty ());
}

TEST (ProjectiveFrame, SettersAndFrameFuseTheSame)
{
  // The setters are a thin layer over integrate(frame): same voxels, colors, free space and
  // carve-only behaviour.
  pcl::SparseTSDFVolume::Parameters p;
  p.voxel_size = 0.01f;
  p.truncation_distance = 0.04f;
  p.use_color = true;
  const Eigen::Isometry3f pose = pcl_ge_test::lookAt ({-0.2f, 0.3f, 0.9f}, {0.f, 0.f, 0.f});
  const auto xyz = pcl_ge_test::renderScene (pcl_ge_test::planeScene (3.f, 0.f), kCamera, pose);
  pcl::PointCloud<pcl::PointXYZRGB>::Ptr cloud (
    new pcl::PointCloud<pcl::PointXYZRGB> (kCamera.width, kCamera.height));
  std::vector<std::uint8_t> carve (cloud->size (), 0);
  for (std::size_t i = 0; i < xyz->size (); ++i)
  {
    (*cloud)[i].getVector3fMap () = (*xyz)[i].getVector3fMap ();
    (*cloud)[i].r = static_cast<std::uint8_t> (i % 251);
    (*cloud)[i].g = 40;
    (*cloud)[i].b = 10;
    carve[i] = (i % 7) == 0;
  }
  pcl::SparseTSDFVolume by_setters (p), by_frame (p);
  by_setters.setInputCloud<pcl::PointXYZRGB> (cloud);
  by_setters.setIntrinsics (kCamera);
  by_setters.setSensorPose (pose);
  by_setters.setInputCarveOnlyMask (carve);
  ASSERT_TRUE (by_setters.integrate ()) << by_setters.getLastError ();

  pcl::ProjectiveFrame frame;
  ASSERT_TRUE (pcl::ProjectiveFrame::fromOrganizedCloud (*cloud, frame));
  frame.intrinsics = kCamera;
  frame.camera_to_map = pose;
  frame.carve_only = carve;
  ASSERT_TRUE (by_frame.integrate (frame)) << by_frame.getLastError ();
  EXPECT_TRUE (sameVoxels (by_setters, by_frame));
  EXPECT_GT (by_frame.numBlocks (), 0u);

  // The carve-only mask matters (the comparison above is not vacuous).
  pcl::SparseTSDFVolume no_carve (p);
  frame.carve_only.clear ();
  ASSERT_TRUE (no_carve.integrate (frame));
  EXPECT_FALSE (sameVoxels (no_carve, by_frame));
}
