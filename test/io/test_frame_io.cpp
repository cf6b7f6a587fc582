// SensorFrame and pose readers: depth PNGs, TUM and 4 x 4 pose files, PCD / depth-PNG frame sequences.
#include <pcl_grasp_envelope/common/pose_utils.h>
#include <pcl_grasp_envelope/io/depth_image.h>
#include <pcl_grasp_envelope/io/frame_sequence.h>
#include <pcl_grasp_envelope/io/pose_io.h>

#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <support/test_data_path.h>

namespace fs = std::filesystem;

namespace
{

// A fresh, empty directory under the build tree for one test.
std::string
scratchDir (const std::string& name)
{
  return pcl_ge_test::scratchDirectory ("frame_io", name);
}

void
writeText (const std::string& path, const std::string& text)
{
  std::ofstream (path) << text;
}

Eigen::Isometry3f
randomPose (std::mt19937& rng)
{
  std::uniform_real_distribution<float> u (-1.f, 1.f);
  Eigen::Quaternionf q (u (rng), u (rng), u (rng), u (rng));
  q.normalize ();
  Eigen::Isometry3f t = Eigen::Isometry3f::Identity ();
  t.linear () = q.toRotationMatrix ();
  t.translation () = Eigen::Vector3f (u (rng), u (rng), u (rng)) * 3.f;
  return t;
}

pcl::RawDepthImage
randomDepth (int w, int h, unsigned seed)
{
  std::mt19937 rng (seed);
  std::uniform_int_distribution<int> d (0, 65535);
  pcl::RawDepthImage img (w, h);
  for (auto& x : img.data)
    x = static_cast<std::uint16_t> (d (rng));
  return img;
}

} // namespace

// ------------------------------------------------------------------ depth PNG

TEST (DepthPNG, RoundTripIsLossless)
{
  const std::string dir = scratchDir ("png_round_trip");
  const pcl::RawDepthImage img = randomDepth (37, 21, 7); // odd sizes, full 16-bit range
  std::string why;
  ASSERT_TRUE (pcl::writeDepthPNG (dir + "/d.png", img, &why)) << why;
  pcl::RawDepthImage back;
  ASSERT_TRUE (pcl::readDepthPNG (dir + "/d.png", back, &why)) << why;
  EXPECT_EQ (back.width, 37);
  EXPECT_EQ (back.height, 21);
  EXPECT_EQ (back.data, img.data);
}

TEST (DepthPNG, MissingFileIsAnError)
{
  pcl::RawDepthImage img;
  std::string why;
  EXPECT_FALSE (pcl::readDepthPNG ("/nonexistent/none.png", img, &why));
  EXPECT_NE (why.find ("/nonexistent/none.png"), std::string::npos) << why;
}

TEST (DepthPNG, NotAPNGIsAnError)
{
  const std::string dir = scratchDir ("png_not");
  writeText (dir + "/x.png", "this is not a png file at all");
  pcl::RawDepthImage img;
  std::string why;
  EXPECT_FALSE (pcl::readDepthPNG (dir + "/x.png", img, &why));
  EXPECT_NE (why.find ("not a PNG"), std::string::npos) << why;
}

TEST (DepthPNG, TruncatedFileIsAnErrorNotACrash)
{
  const std::string dir = scratchDir ("png_truncated");
  ASSERT_TRUE (pcl::writeDepthPNG (dir + "/d.png", randomDepth (64, 48, 3)));
  const auto full = fs::file_size (dir + "/d.png");
  fs::resize_file (dir + "/d.png", full / 2);
  pcl::RawDepthImage img;
  std::string why;
  EXPECT_FALSE (pcl::readDepthPNG (dir + "/d.png", img, &why));
  EXPECT_NE (why.find ("corrupt or truncated"), std::string::npos) << why;
}

TEST (DepthPNG, EightBitImageIsRejected)
{
  PCL_GE_REQUIRE_DATA ("tum_single_frame/TUM_color.png");
  pcl::RawDepthImage img;
  std::string why;
  EXPECT_FALSE (pcl::readDepthPNG (pcl_ge_test::dataPath ("tum_single_frame/TUM_color.png"), img, &why));
  EXPECT_NE (why.find ("16-bit"), std::string::npos) << why;
}

TEST (DepthPNG, EmptyImageIsNotWritten)
{
  std::string why;
  EXPECT_FALSE (pcl::writeDepthPNG (scratchDir ("png_empty") + "/e.png", pcl::RawDepthImage (), &why));
  EXPECT_FALSE (why.empty ());
}

TEST (DepthImageToCloud, BackProjectsAndMarksInvalidPixels)
{
  const pcl::CameraIntrinsics k (100.f, 110.f, 2.f, 1.5f, 4, 3);
  pcl::RawDepthImage img (4, 3, 2000); // 2 m at 1000 units per metre
  img.at (1, 1) = 0;
  img.at (2, 1) = 65535;
  img.at (3, 2) = 5000; // 5 m: beyond the 4 m limit below
  pcl::PointCloud<pcl::PointXYZRGBL> cloud;
  std::string why;
  ASSERT_TRUE (pcl::depthImageToCloud (img, k, 1000.f, cloud, 4.f, &why)) << why;
  ASSERT_EQ (cloud.width, 4u);
  ASSERT_EQ (cloud.height, 3u);
  EXPECT_TRUE (std::isnan (cloud (1, 1).z));
  EXPECT_TRUE (std::isnan (cloud (2, 1).z));
  EXPECT_TRUE (std::isnan (cloud (3, 2).z));
  const auto& p = cloud (0, 2);
  EXPECT_FLOAT_EQ (p.z, 2.f);
  EXPECT_FLOAT_EQ (p.x, (0.f - 2.f) * 2.f / 100.f);
  EXPECT_FLOAT_EQ (p.y, (2.f - 1.5f) * 2.f / 110.f);
  EXPECT_EQ (p.label, 0u);
}

TEST (DepthImageToCloud, SizeMismatchIsAnError)
{
  pcl::PointCloud<pcl::PointXYZ> cloud;
  std::string why;
  EXPECT_FALSE (pcl::depthImageToCloud (pcl::RawDepthImage (640, 480),
                                        pcl::CameraIntrinsics (500, 500, 160, 120, 320, 240), 1000.f, cloud,
                                        &why));
  EXPECT_NE (why.find ("640 x 480"), std::string::npos) << why;
  EXPECT_FALSE (pcl::depthImageToCloud (
    pcl::RawDepthImage (320, 240), pcl::CameraIntrinsics (500, 500, 160, 120, 320, 240), 0.f, cloud, &why));
  EXPECT_NE (why.find ("depth scale"), std::string::npos) << why;
}

TEST (DepthImageToCloud, CloudToDepthRoundTrip)
{
  const pcl::CameraIntrinsics k (300.f, 300.f, 31.5f, 23.5f, 64, 48);
  pcl::RawDepthImage img = randomDepth (64, 48, 11);
  for (auto& d : img.data)
    if (d == 65535)
      d = 0;
  pcl::PointCloud<pcl::PointXYZ> cloud;
  ASSERT_TRUE (pcl::depthImageToCloud (img, k, 5000.f, cloud));
  pcl::RawDepthImage back;
  ASSERT_TRUE (pcl::cloudToDepthImage (cloud, 5000.f, back));
  EXPECT_EQ (back.data, img.data);
}

// ------------------------------------------------------------------ poses

TEST (TUMPoses, RoundTripKeepsPosesAndTimestamps)
{
  std::mt19937 rng (5);
  std::vector<pcl::StampedPose> poses (20);
  for (std::size_t i = 0; i < poses.size (); ++i)
  {
    poses[i].timestamp = 1305031102.175304 + 0.033 * i;
    poses[i].camera_to_map = randomPose (rng);
  }
  const std::string path = scratchDir ("tum_round_trip") + "/poses.txt";
  std::string why;
  ASSERT_TRUE (pcl::writeTUMPoses (path, poses, &why)) << why;
  std::vector<pcl::StampedPose> back;
  ASSERT_TRUE (pcl::readTUMPoses (path, back, &why)) << why;
  ASSERT_EQ (back.size (), poses.size ());
  for (std::size_t i = 0; i < poses.size (); ++i)
  {
    EXPECT_NEAR (back[i].timestamp, poses[i].timestamp, 1e-6);
    EXPECT_TRUE (back[i].camera_to_map.matrix ().isApprox (poses[i].camera_to_map.matrix (), 1e-5f))
      << "pose " << i;
  }
}

TEST (TUMPoses, CommentsAndBlankLinesAreSkipped)
{
  const std::string path = scratchDir ("tum_comments") + "/poses.txt";
  writeText (path, "# ground truth\n\n1.0 1 2 3 0 0 0 1  # identity rotation\n   \n2.5 0 0 0 0 0 1 0\n");
  std::vector<pcl::StampedPose> poses;
  std::string why;
  ASSERT_TRUE (pcl::readTUMPoses (path, poses, &why)) << why;
  ASSERT_EQ (poses.size (), 2u);
  EXPECT_DOUBLE_EQ (poses[0].timestamp, 1.0);
  EXPECT_TRUE (poses[0].camera_to_map.translation ().isApprox (Eigen::Vector3f (1, 2, 3)));
  EXPECT_NEAR ((poses[1].camera_to_map.linear () * Eigen::Vector3f::UnitX ()).x (), -1.f, 1e-6f);
}

TEST (TUMPoses, MalformedLineNamesFileAndLine)
{
  const std::string path = scratchDir ("tum_malformed") + "/poses.txt";
  writeText (path, "1 0 0 0 0 0 0 1\n2 0 0 0 0 0 1\n");
  std::vector<pcl::StampedPose> poses;
  std::string why;
  EXPECT_FALSE (pcl::readTUMPoses (path, poses, &why));
  EXPECT_NE (why.find (path + ":2"), std::string::npos) << why;
  writeText (path, "1 0 0 0 0 0 0 1\n2 0 0 zero 0 0 0 1\n");
  EXPECT_FALSE (pcl::readTUMPoses (path, poses, &why));
  EXPECT_NE (why.find (path + ":2"), std::string::npos) << why;
  writeText (path, "1 0 0 0 0 0 0 3\n"); // quaternion norm 3: not a rotation
  EXPECT_FALSE (pcl::readTUMPoses (path, poses, &why));
  EXPECT_NE (why.find (path + ":1"), std::string::npos) << why;
  EXPECT_FALSE (pcl::readTUMPoses (path + ".missing", poses, &why));
}

TEST (PoseMatrixFile, RoundTrip)
{
  std::mt19937 rng (9);
  const Eigen::Isometry3f pose = randomPose (rng);
  const std::string path = scratchDir ("matrix_round_trip") + "/frame-000000.pose.txt";
  std::string why;
  ASSERT_TRUE (pcl::writePoseMatrixFile (path, pose, &why)) << why;
  Eigen::Isometry3f back;
  ASSERT_TRUE (pcl::readPoseMatrixFile (path, back, &why)) << why;
  EXPECT_TRUE (back.matrix ().isApprox (pose.matrix (), 1e-6f));
}

TEST (PoseMatrixFile, NonRigidAndMalformedAreErrors)
{
  const std::string dir = scratchDir ("matrix_bad");
  Eigen::Isometry3f pose;
  std::string why;
  writeText (dir + "/scaled.txt", "2 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
  EXPECT_FALSE (pcl::readPoseMatrixFile (dir + "/scaled.txt", pose, &why));
  EXPECT_NE (why.find ("not rigid"), std::string::npos) << why;
  writeText (dir + "/short.txt", "1 0 0 0\n0 1 0 0\n0 0 1\n0 0 0 1\n");
  EXPECT_FALSE (pcl::readPoseMatrixFile (dir + "/short.txt", pose, &why));
  EXPECT_NE (why.find ("short.txt:3"), std::string::npos) << why;
  writeText (dir + "/three_rows.txt", "1 0 0 0\n0 1 0 0\n0 0 1 0\n");
  EXPECT_FALSE (pcl::readPoseMatrixFile (dir + "/three_rows.txt", pose, &why));
  EXPECT_NE (why.find ("4 rows"), std::string::npos) << why;
}

TEST (PoseMatrixFile, ReadsSevenScenesPose)
{
  PCL_GE_REQUIRE_DATA ("7scenes_redkitchen/frames/frame-000000.pose.txt");
  Eigen::Isometry3f pose;
  std::string why;
  ASSERT_TRUE (pcl::readPoseMatrixFile (
    pcl_ge_test::dataPath ("7scenes_redkitchen/frames/frame-000000.pose.txt"), pose, &why))
    << why;
  EXPECT_NEAR (pose (0, 0), 0.9093129f, 1e-6f);
  EXPECT_NEAR (pose (0, 3), -0.34045634f, 1e-6f);
  EXPECT_NEAR (pose (2, 3), 0.29656917f, 1e-6f);
}

// ------------------------------------------------------------------ sequences

TEST (FrameSequence, SevenScenesDepthDirectoryWithPerFramePoses)
{
  PCL_GE_REQUIRE_DATA ("7scenes_redkitchen/frames");
  pcl::FrameSequence seq;
  seq.setStride (3);
  seq.setMaxFrames (5);
  const pcl::CameraIntrinsics k (585.f, 585.f, 320.f, 240.f, 640, 480);
  ASSERT_TRUE (seq.openDepthDirectory (pcl_ge_test::dataPath ("7scenes_redkitchen/frames"), k, 1000.f))
    << seq.getLastError ();
  EXPECT_EQ (seq.numFiles (), 334u); // the color JPGs and pose files are not frames
  EXPECT_EQ (seq.size (), 5u);
  EXPECT_EQ (seq.getPoseSource (), pcl::PoseSource::PER_FRAME_MATRIX);
  pcl::SensorFrame f;
  ASSERT_TRUE (seq.readFrame (1, f)) << seq.getLastError ();
  EXPECT_EQ (f.file_index, 3u);
  EXPECT_NE (f.source_path.find ("frame-000009.depth.png"), std::string::npos) << f.source_path;
  ASSERT_TRUE (f.has_pose);
  Eigen::Isometry3f expected;
  ASSERT_TRUE (pcl::readPoseMatrixFile (
    pcl_ge_test::dataPath ("7scenes_redkitchen/frames/frame-000009.pose.txt"), expected));
  EXPECT_TRUE (f.camera_to_map.isApprox (expected));
  ASSERT_TRUE (f.cloud);
  EXPECT_EQ (f.cloud->width, 640u);
  EXPECT_EQ (f.cloud->height, 480u);
  std::size_t finite = 0;
  float max_z = 0.f;
  for (const auto& p : *f.cloud)
    if (std::isfinite (p.z))
    {
      ++finite;
      max_z = std::max (max_z, p.z);
      EXPECT_EQ (p.label, 0u);
    }
  // ~11% of 7-Scenes pixels are invalid; valid depth is below 4 m (65535 never becomes 65.5 m).
  EXPECT_GT (finite, 640u * 480u * 7 / 10);
  EXPECT_LT (max_z, 4.1f);
  EXPECT_FALSE (f.intrinsics_estimated);
  EXPECT_FLOAT_EQ (f.intrinsics.fx, 585.f);
}

TEST (FrameSequence, SevenScenesSaturatedPixelsAreInvalid)
{
  PCL_GE_REQUIRE_DATA ("7scenes_redkitchen/frames");
  // Find a frame holding 65535 (19 of the 334 do) and check none of it survives.
  std::vector<std::string> files;
  ASSERT_TRUE (
    pcl::listFilesWithSuffix (pcl_ge_test::dataPath ("7scenes_redkitchen/frames"), ".depth.png", files));
  for (const auto& path : files)
  {
    pcl::RawDepthImage img;
    ASSERT_TRUE (pcl::readDepthPNG (path, img));
    const auto saturated = std::count (img.data.begin (), img.data.end (), pcl::RawDepthImage::kSaturated);
    if (saturated == 0)
      continue;
    pcl::PointCloud<pcl::PointXYZ> cloud;
    ASSERT_TRUE (
      pcl::depthImageToCloud (img, pcl::CameraIntrinsics (585, 585, 320, 240, 640, 480), 1000.f, cloud));
    std::size_t nan = 0;
    for (std::size_t i = 0; i < img.data.size (); ++i)
      if (img.data[i] == pcl::RawDepthImage::kSaturated)
        nan += std::isnan (cloud[i].z) ? 1 : 0;
    EXPECT_EQ (nan, static_cast<std::size_t> (saturated)) << path;
    return;
  }
  FAIL () << "no 7-Scenes frame with 65535 pixels found (SOURCE.md says 19 have them)";
}

TEST (FrameSequence, TUMSingleFrameAtFiveThousandUnitsPerMetre)
{
  PCL_GE_REQUIRE_DATA ("tum_single_frame/TUM_depth.png");
  // The folder holds TUM_color.png too (8-bit): copy the depth alone into a directory.
  const std::string dir = scratchDir ("tum_single");
  fs::copy_file (pcl_ge_test::dataPath ("tum_single_frame/TUM_depth.png"), dir + "/TUM_depth.png");
  pcl::FrameSequence seq;
  ASSERT_TRUE (seq.openDepthDirectory (dir, pcl::CameraIntrinsics::primeSenseDefault (), 5000.f))
    << seq.getLastError ();
  ASSERT_EQ (seq.size (), 1u);
  EXPECT_FALSE (seq.hasPoses ());
  pcl::SensorFrame f;
  ASSERT_TRUE (seq.readFrame (0, f)) << seq.getLastError ();
  EXPECT_FALSE (f.has_pose);
  std::vector<float> z;
  for (const auto& p : *f.cloud)
    if (std::isfinite (p.z))
      z.push_back (p.z);
  ASSERT_FALSE (z.empty ());
  std::nth_element (z.begin (), z.begin () + z.size () / 2, z.end ());
  // SOURCE.md: depth 1.46–9.3 m, median 2.4 m, 19% invalid.
  EXPECT_NEAR (z[z.size () / 2], 2.4f, 0.1f);
  EXPECT_NEAR (static_cast<double> (z.size ()) / (640 * 480), 0.81, 0.02);
}

TEST (FrameSequence, PCDGrabberSequenceIgnoresTIFFsAndEstimatesIntrinsics)
{
  PCL_GE_REQUIRE_DATA ("pcl_test_clouds/grabber_sequence");
  pcl::FrameSequence seq;
  ASSERT_TRUE (seq.openPCDDirectory (pcl_ge_test::dataPath ("pcl_test_clouds/grabber_sequence")))
    << seq.getLastError ();
  ASSERT_EQ (seq.size (), 3u);
  EXPECT_FALSE (seq.hasPoses ());
  pcl::SensorFrame f0, f1;
  ASSERT_TRUE (seq.readFrame (0, f0)) << seq.getLastError ();
  ASSERT_TRUE (seq.readFrame (1, f1)) << seq.getLastError ();
  EXPECT_EQ (f0.cloud->width, 640u);
  EXPECT_EQ (f0.cloud->height, 480u);
  EXPECT_TRUE (f0.intrinsics_estimated);
  EXPECT_NEAR (f0.intrinsics.fx, 525.f, 1.f);
  EXPECT_NEAR (f0.intrinsics.cy, 240.f, 1.f);
  // PCL grabber names carry the time: frames are ~0.25 s apart.
  EXPECT_NEAR (f1.timestamp - f0.timestamp, 0.254471, 1e-4);
  bool colored = false;
  for (const auto& p : *f0.cloud)
  {
    EXPECT_EQ (p.label, 0u);
    colored = colored || (p.r != p.g || p.g != p.b);
  }
  EXPECT_TRUE (colored);
}

TEST (FrameSequence, PCDDirectoryWithTUMPoses)
{
  const std::string dir = scratchDir ("pcd_tum");
  const pcl::CameraIntrinsics k (50.f, 50.f, 7.5f, 5.5f, 16, 12);
  std::mt19937 rng (3);
  std::vector<pcl::StampedPose> poses;
  for (int i = 0; i < 4; ++i)
  {
    pcl::PointCloud<pcl::PointXYZRGBL> cloud (16, 12);
    for (int v = 0; v < 12; ++v)
      for (int u = 0; u < 16; ++u)
      {
        const Eigen::Vector3f p = k.backProject (u, v, 1.f + 0.1f * i);
        auto& q = cloud (u, v);
        q.x = p.x ();
        q.y = p.y ();
        q.z = p.z ();
        q.label = static_cast<std::uint32_t> (i + 1);
      }
    char name[32];
    std::snprintf (name, sizeof (name), "/f%03d.pcd", i);
    ASSERT_EQ (pcl::io::savePCDFileBinary (dir + name, cloud), 0);
    poses.push_back ({10.0 + i, randomPose (rng)});
  }
  ASSERT_TRUE (pcl::writeTUMPoses (dir + "/../pcd_tum_poses.txt", poses));
  pcl::FrameSequence seq;
  seq.setStride (2);
  ASSERT_TRUE (seq.openPCDDirectory (dir, dir + "/../pcd_tum_poses.txt")) << seq.getLastError ();
  ASSERT_EQ (seq.size (), 2u);
  pcl::SensorFrame f;
  ASSERT_TRUE (seq.readFrame (1, f)) << seq.getLastError ();
  EXPECT_EQ (f.file_index, 2u);
  EXPECT_DOUBLE_EQ (f.timestamp, 12.0);
  EXPECT_TRUE (f.camera_to_map.isApprox (poses[2].camera_to_map, 1e-5f));
  EXPECT_EQ ((*f.cloud) (3, 3).label, 3u); // labels in the file are kept
  EXPECT_NEAR (f.intrinsics.fx, 50.f, 1e-2f);

  // Fewer pose lines than frames is an error naming both counts.
  poses.pop_back ();
  ASSERT_TRUE (pcl::writeTUMPoses (dir + "/../pcd_tum_poses.txt", poses));
  EXPECT_FALSE (seq.openPCDDirectory (dir, dir + "/../pcd_tum_poses.txt"));
  EXPECT_NE (seq.getLastError ().find ("3 poses for 4 frames"), std::string::npos) << seq.getLastError ();
}

TEST (FrameSequence, DepthDirectoryWithWrittenPoseFilesRoundTrips)
{
  const std::string dir = scratchDir ("depth_per_frame");
  const pcl::CameraIntrinsics k (40.f, 40.f, 9.5f, 7.5f, 20, 16);
  std::mt19937 rng (4);
  std::vector<Eigen::Isometry3f> poses;
  for (int i = 0; i < 3; ++i)
  {
    char stem[32];
    std::snprintf (stem, sizeof (stem), "/frame-%06d", i);
    ASSERT_TRUE (pcl::writeDepthPNG (dir + stem + ".depth.png", pcl::RawDepthImage (20, 16, 1000 + 100 * i)));
    poses.push_back (randomPose (rng));
    ASSERT_TRUE (pcl::writePoseMatrixFile (dir + stem + ".pose.txt", poses.back ()));
  }
  pcl::FrameSequence seq;
  ASSERT_TRUE (seq.openDepthDirectory (dir, k, 1000.f)) << seq.getLastError ();
  ASSERT_EQ (seq.size (), 3u);
  pcl::SensorFrame f;
  ASSERT_TRUE (seq.readFrame (2, f));
  EXPECT_TRUE (f.camera_to_map.isApprox (poses[2], 1e-6f));
  EXPECT_FLOAT_EQ ((*f.cloud) (0, 0).z, 1.2f);

  // A missing pose file for one frame is an error naming it.
  fs::remove (dir + "/frame-000001.pose.txt");
  EXPECT_FALSE (seq.openDepthDirectory (dir, k, 1000.f));
  EXPECT_NE (seq.getLastError ().find ("frame-000001.pose.txt"), std::string::npos) << seq.getLastError ();
}

TEST (FrameSequence, BadInputsAreClearErrors)
{
  pcl::FrameSequence seq;
  EXPECT_FALSE (seq.openPCDDirectory ("/nonexistent/dir"));
  EXPECT_NE (seq.getLastError ().find ("does not exist"), std::string::npos) << seq.getLastError ();

  const std::string empty = scratchDir ("empty");
  EXPECT_FALSE (seq.openPCDDirectory (empty));
  EXPECT_NE (seq.getLastError ().find ("no frames"), std::string::npos) << seq.getLastError ();
  EXPECT_FALSE (seq.openDepthDirectory (empty, pcl::CameraIntrinsics::primeSenseDefault (), 1000.f));
  EXPECT_NE (seq.getLastError ().find ("no frames"), std::string::npos) << seq.getLastError ();

  pcl::SensorFrame f;
  EXPECT_FALSE (seq.readFrame (0, f)); // nothing open

  // Depth images of another size than the intrinsics.
  const std::string mismatch = scratchDir ("mismatch");
  ASSERT_TRUE (pcl::writeDepthPNG (mismatch + "/a.png", pcl::RawDepthImage (32, 24, 1000)));
  EXPECT_FALSE (seq.openDepthDirectory (mismatch, pcl::CameraIntrinsics::primeSenseDefault (), 1000.f));
  EXPECT_NE (seq.getLastError ().find ("32 x 24"), std::string::npos) << seq.getLastError ();
  EXPECT_FALSE (seq.openDepthDirectory (mismatch, pcl::CameraIntrinsics (), 1000.f));
  EXPECT_NE (seq.getLastError ().find ("invalid intrinsics"), std::string::npos) << seq.getLastError ();

  // A corrupt PNG after a good one: open succeeds, reading the bad frame fails with its name.
  ASSERT_TRUE (pcl::writeDepthPNG (mismatch + "/b.png", pcl::RawDepthImage (32, 24, 1000)));
  fs::resize_file (mismatch + "/b.png", 40);
  const pcl::CameraIntrinsics k (30, 30, 15.5f, 11.5f, 32, 24);
  ASSERT_TRUE (seq.openDepthDirectory (mismatch, k, 1000.f)) << seq.getLastError ();
  ASSERT_TRUE (seq.readFrame (0, f));
  EXPECT_FALSE (seq.readFrame (1, f));
  EXPECT_NE (seq.getLastError ().find ("b.png"), std::string::npos) << seq.getLastError ();
  EXPECT_FALSE (seq.readFrame (2, f)); // out of range

  // Corrupt and unorganized PCD files.
  const std::string pcd = scratchDir ("bad_pcd");
  writeText (pcd + "/a.pcd", "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
                             "WIDTH 10\nHEIGHT 10\nPOINTS 100\nDATA binary\n\x01\x02");
  ASSERT_TRUE (seq.openPCDDirectory (pcd));
  EXPECT_FALSE (seq.readFrame (0, f));
  EXPECT_NE (seq.getLastError ().find ("a.pcd"), std::string::npos) << seq.getLastError ();
  pcl::PointCloud<pcl::PointXYZ> unorganized;
  unorganized.push_back ({0.f, 0.f, 1.f});
  fs::remove (pcd + "/a.pcd");
  ASSERT_EQ (pcl::io::savePCDFileASCII (pcd + "/u.pcd", unorganized), 0);
  ASSERT_TRUE (seq.openPCDDirectory (pcd));
  EXPECT_FALSE (seq.readFrame (0, f));
  EXPECT_NE (seq.getLastError ().find ("not an organized"), std::string::npos) << seq.getLastError ();
}
