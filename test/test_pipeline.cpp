// The end-to-end pipeline: frame sources (simulator, PCD / depth directories, OpenNI2) and
// their bad inputs.
#include <common/test_data_path.h>

#include <pcl_grasp_envelope/frame_source.h>
#include <pcl_grasp_envelope/pose_io.h>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

namespace fs = std::filesystem;

namespace {

std::string
scratchDir (const std::string& name)
{
  const fs::path dir = fs::path (PCL_GE_BINARY_DIR) / "test_scratch" / "pipeline" / name;
  fs::remove_all (dir);
  fs::create_directories (dir);
  return dir.string ();
}

void
writeText (const std::string& path, const std::string& text)
{
  std::ofstream (path) << text;
}

const char* kGrabberSequence = "pcl_test_clouds/grabber_sequence";

} // namespace

// ------------------------------------------------------------------------------ sources

TEST (FrameSource, SimulatorDeliversLabelledPosedFrames)
{
  pcl::SimulatorFrameSource source;
  ASSERT_TRUE (source.open ()) << source.getLastError ();
  ASSERT_TRUE (source.getScene ());
  EXPECT_EQ (source.size (), 3u);  // robot cameras: three observation poses
  EXPECT_TRUE (source.hasInstanceLabels ());
  EXPECT_TRUE (source.hasPoses ());
  pcl::Frame f;
  std::size_t n = 0, labelled = 0;
  while (source.next (f))
  {
    ++n;
    ASSERT_TRUE (f.cloud);
    EXPECT_TRUE (f.has_pose);
    EXPECT_EQ (f.cloud->width, 640u);
    for (const auto& p : *f.cloud)
      labelled += p.label != 0 ? 1 : 0;
  }
  EXPECT_TRUE (source.getLastError ().empty ());
  EXPECT_EQ (n, 3u);
  EXPECT_GT (labelled, 1000u);
}

TEST (FrameSource, SimulatorBadSettingsAreAnError)
{
  pcl::SceneSimulator sim;
  sim.setNumObjects (0);
  pcl::SimulatorFrameSource source (sim);
  EXPECT_FALSE (source.open ());
  EXPECT_NE (source.getLastError ().find ("simulator"), std::string::npos) << source.getLastError ();
}

TEST (FrameSource, MissingDirectoryIsNamed)
{
  const std::string dir = (fs::path (PCL_GE_BINARY_DIR) / "no_such_directory_for_pipeline").string ();
  auto pcd = pcl::SequenceFrameSource::pcdDirectory (dir);
  EXPECT_FALSE (pcd->open ());
  EXPECT_NE (pcd->getLastError ().find (dir), std::string::npos) << pcd->getLastError ();
  auto depth = pcl::SequenceFrameSource::depthDirectory (dir, pcl::CameraIntrinsics::primeSenseDefault (), 1000.f);
  EXPECT_FALSE (depth->open ());
  EXPECT_NE (depth->getLastError ().find (dir), std::string::npos) << depth->getLastError ();
}

TEST (FrameSource, DirectoryWithoutFramesIsAnError)
{
  const std::string dir = scratchDir ("empty");
  writeText (dir + "/readme.txt", "not a frame\n");
  auto pcd = pcl::SequenceFrameSource::pcdDirectory (dir);
  EXPECT_FALSE (pcd->open ());
  EXPECT_NE (pcd->getLastError ().find ("no frames"), std::string::npos) << pcd->getLastError ();
  auto depth = pcl::SequenceFrameSource::depthDirectory (dir, pcl::CameraIntrinsics::primeSenseDefault (), 1000.f);
  EXPECT_FALSE (depth->open ());
  EXPECT_NE (depth->getLastError ().find ("no frames"), std::string::npos) << depth->getLastError ();
}

TEST (FrameSource, UnreadablePCDIsAnError)
{
  const std::string dir = scratchDir ("corrupt");
  writeText (dir + "/frame_000.pcd", "# .PCD v0.7\nFIELDS x y z\nthis is not a point cloud\n");
  auto pcd = pcl::SequenceFrameSource::pcdDirectory (dir);
  EXPECT_FALSE (pcd->open ());
  EXPECT_NE (pcd->getLastError ().find ("frame_000.pcd"), std::string::npos) << pcd->getLastError ();
}

TEST (FrameSource, PosesFileShorterThanFramesIsAnError)
{
  PCL_GE_REQUIRE_DATA (kGrabberSequence);
  const std::string dir = pcl_ge_test::dataPath (kGrabberSequence);
  const std::string poses = scratchDir ("short_poses") + "/poses.txt";
  writeText (poses, "0 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n");  // 2 lines for 3 frames
  auto pcd = pcl::SequenceFrameSource::pcdDirectory (dir, poses);
  EXPECT_FALSE (pcd->open ());
  EXPECT_NE (pcd->getLastError ().find ("2 poses for 3 frames"), std::string::npos) << pcd->getLastError ();
}

TEST (FrameSource, MalformedPoseLineIsNamed)
{
  PCL_GE_REQUIRE_DATA (kGrabberSequence);
  const std::string dir = pcl_ge_test::dataPath (kGrabberSequence);
  const std::string poses = scratchDir ("bad_poses") + "/poses.txt";
  writeText (poses, "0 0 0 0 0 0 0 1\n1 0 0 zero 0 0 0 1\n2 0 0 0 0 0 0 1\n");
  auto pcd = pcl::SequenceFrameSource::pcdDirectory (dir, poses);
  EXPECT_FALSE (pcd->open ());
  EXPECT_NE (pcd->getLastError ().find ("poses.txt:2"), std::string::npos) << pcd->getLastError ();
  const std::string missing = scratchDir ("missing_poses") + "/none.txt";
  auto pcd2 = pcl::SequenceFrameSource::pcdDirectory (dir, missing);
  EXPECT_FALSE (pcd2->open ());
  EXPECT_NE (pcd2->getLastError ().find (missing), std::string::npos) << pcd2->getLastError ();
}

TEST (FrameSource, RealPCDSequenceWithoutPoses)
{
  PCL_GE_REQUIRE_DATA (kGrabberSequence);
  auto pcd = pcl::SequenceFrameSource::pcdDirectory (pcl_ge_test::dataPath (kGrabberSequence));
  ASSERT_TRUE (pcd->open ()) << pcd->getLastError ();
  EXPECT_EQ (pcd->size (), 3u);
  EXPECT_FALSE (pcd->hasPoses ());
  EXPECT_FALSE (pcd->hasInstanceLabels ());
  pcl::Frame f;
  ASSERT_TRUE (pcd->next (f)) << pcd->getLastError ();
  EXPECT_EQ (f.cloud->height, 480u);
  EXPECT_NEAR (f.intrinsics.fx, 525.f, 5.f);
}

TEST (FrameSource, AbsentOpenNI2DeviceIsAClearError)
{
  // No sensor is attached on test machines: open() must fail with a message, not throw.
  pcl::OpenNI2Source source ("#7", 1, 0.5);
  bool opened = false;
  ASSERT_NO_THROW (opened = source.open ());
  if (opened)
    GTEST_SKIP () << "an OpenNI2 device is attached";
  EXPECT_NE (source.getLastError ().find ("OpenNI2"), std::string::npos) << source.getLastError ();
  pcl::Frame f;
  EXPECT_FALSE (source.next (f));
}

TEST (FrameSource, IntrinsicsParsing)
{
  pcl::CameraIntrinsics k;
  ASSERT_TRUE (pcl::parseIntrinsics ("585 585 320 240 640 480", k));
  EXPECT_FLOAT_EQ (k.fx, 585.f);
  EXPECT_EQ (k.height, 480);
  ASSERT_TRUE (pcl::parseIntrinsics ("525.5,525.5,319.5,239.5,640,480", k));
  EXPECT_FLOAT_EQ (k.cx, 319.5f);
  ASSERT_TRUE (pcl::parseIntrinsics ("primesense", k));
  EXPECT_FLOAT_EQ (k.fx, 525.f);
  std::string why;
  EXPECT_FALSE (pcl::parseIntrinsics ("585 585 320 240", k, &why));
  EXPECT_NE (why.find ("6 numbers"), std::string::npos) << why;
  EXPECT_FALSE (pcl::parseIntrinsics ("585 585 320 240 640 x", k, &why));
  EXPECT_NE (why.find ("'x'"), std::string::npos) << why;
  EXPECT_FALSE (pcl::parseIntrinsics ("-5 585 320 240 640 480", k, &why));
  EXPECT_FALSE (pcl::parseIntrinsics ("585 585 320 240 640.5 480", k, &why));
}
