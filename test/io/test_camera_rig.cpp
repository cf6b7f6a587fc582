// Intrinsics per frame and per camera in depth directories, camera rigs and their background
// frames: the two-camera picking bin (real data), and synthetic directories for precedence,
// per-frame image sizes and bad intrinsics files.
#include <pcl_grasp_envelope/io/depth_image.h>
#include <pcl_grasp_envelope/io/frame_sequence.h>
#include <pcl_grasp_envelope/io/frame_source.h>
#include <pcl_grasp_envelope/io/intrinsics_io.h>
#include <pcl_grasp_envelope/io/pose_io.h>

#include <pcl/common/transforms.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <support/test_data_path.h>

namespace fs = std::filesystem;

namespace
{

const std::string kBin = "arc2017_bin_two_views";

// A fresh, empty directory under the build tree for one test.
std::string
scratchDir (const std::string& name)
{
  return pcl_ge_test::scratchDirectory ("camera_rig", name);
}

void
writeText (const std::string& path, const std::string& text)
{
  std::ofstream (path) << text;
}

float
median (std::vector<float> v)
{
  if (v.empty ())
    return std::nanf ("");
  std::nth_element (v.begin (), v.begin () + v.size () / 2, v.end ());
  return v[v.size () / 2];
}

// The finite points of a frame in the world frame, inside the axis-aligned box [lo, hi].
pcl::PointCloud<pcl::PointXYZ>::Ptr
worldPoints (const pcl::SensorFrame& f, const Eigen::Vector3f& lo, const Eigen::Vector3f& hi)
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr out (new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& p : *f.cloud)
  {
    if (!std::isfinite (p.z))
      continue;
    const Eigen::Vector3f w = f.camera_to_map * p.getVector3fMap ();
    if ((w.array () >= lo.array ()).all () && (w.array () <= hi.array ()).all ())
      out->push_back (pcl::PointXYZ (w.x (), w.y (), w.z ()));
  }
  return out;
}

// Median distance from every \a step-th point of \a from, shifted by \a shift, to its nearest
// neighbour in the cloud of \a tree.
float
medianNearestDistance (const pcl::KdTreeFLANN<pcl::PointXYZ>& tree,
                       const pcl::PointCloud<pcl::PointXYZ>& from,
                       const Eigen::Vector3f& shift = Eigen::Vector3f::Zero (), std::size_t step = 1)
{
  std::vector<int> index (1);
  std::vector<float> d2 (1);
  std::vector<float> d;
  for (std::size_t i = 0; i < from.size (); i += step)
  {
    pcl::PointXYZ p = from[i];
    p.getVector3fMap () += shift;
    if (tree.nearestKSearch (p, 1, index, d2) == 1)
      d.push_back (std::sqrt (d2[0]));
  }
  return median (d);
}

float
medianDepth (const pcl::SensorFrame& f, std::size_t& valid)
{
  std::vector<float> z;
  for (const auto& p : *f.cloud)
    if (std::isfinite (p.z))
      z.push_back (p.z);
  valid = z.size ();
  return median (z);
}

// The bin: bottom centre in the world frame (bin-position.txt), metres.
const Eigen::Vector3f kBinBottom (0.9745f, 0.1828f, -0.22f);

} // namespace

// ------------------------------------------------------------------ the two-camera bin

TEST (CameraRig, BinViewsLoadWithTheirOwnIntrinsicsSizesAndPoses)
{
  PCL_GE_REQUIRE_DATA (kBin);
  const std::string dir = pcl_ge_test::dataPath (kBin);
  pcl::FrameSequence seq;
  ASSERT_TRUE (seq.openDepthDirectory (dir, 10000.f)) << seq.getLastError ();
  // input-0 and input-1; the backgrounds and the fused height map are not frames.
  ASSERT_EQ (seq.size (), 2u);
  EXPECT_EQ (fs::path (seq.framePath (0)).filename (), "input-0.depth.png");
  EXPECT_EQ (fs::path (seq.framePath (1)).filename (), "input-1.depth.png");
  EXPECT_EQ (seq.getPoseSource (), pcl::PoseSource::PER_FRAME_MATRIX);
  EXPECT_EQ (seq.numFramesWithIntrinsicsFiles (), 2u);
  EXPECT_EQ (seq.getBackgroundCameras (), (std::vector<int>{0, 1}));

  // K as the camera files hold it: different per camera.
  const float expected[2][4]
    = {{619.871277f, 619.871338f, 314.241211f, 238.906021f}, {616.850f, 616.850f, 310.509f, 247.691f}};
  // Median depth of each view as documented with the data: 0.78 m and 0.57 m (0.1 mm units, 10000
  // per metre; 1000 would put them at 7.8 m and 5.7 m).
  const float median_depth[2] = {0.78f, 0.57f};
  for (int c = 0; c < 2; ++c)
  {
    pcl::SensorFrame f;
    ASSERT_TRUE (seq.readFrame (c, f)) << seq.getLastError ();
    EXPECT_EQ (f.camera, c);
    EXPECT_NEAR (f.intrinsics.fx, expected[c][0], 1e-2f);
    EXPECT_NEAR (f.intrinsics.fy, expected[c][1], 1e-2f);
    EXPECT_NEAR (f.intrinsics.cx, expected[c][2], 1e-2f);
    EXPECT_NEAR (f.intrinsics.cy, expected[c][3], 1e-2f);
    EXPECT_EQ (f.intrinsics.width, 640);
    EXPECT_EQ (f.intrinsics.height, 480);
    EXPECT_EQ (f.cloud->width, 640u);
    EXPECT_EQ (f.cloud->height, 480u);
    EXPECT_EQ (fs::path (f.intrinsics_path).filename (), "camera-" + std::to_string (c) + ".intrinsics.txt");
    Eigen::Isometry3f pose;
    ASSERT_TRUE (pcl::readPoseMatrixFile (dir + "/camera-" + std::to_string (c) + ".pose.txt", pose));
    EXPECT_TRUE (f.has_pose);
    EXPECT_TRUE (f.camera_to_map.isApprox (pose, 1e-6f));
    std::size_t valid = 0;
    EXPECT_NEAR (medianDepth (f, valid), median_depth[c], 0.01f) << "camera " << c;
    EXPECT_GT (valid, 640u * 480u / 2) << "camera " << c;
  }
}

TEST (CameraRig, BinViewsMeetInTheWorldFrame)
{
  PCL_GE_REQUIRE_DATA (kBin);
  pcl::FrameSequence seq;
  ASSERT_TRUE (seq.openDepthDirectory (pcl_ge_test::dataPath (kBin), 10000.f)) << seq.getLastError ();
  pcl::SensorFrame f0, f1;
  ASSERT_TRUE (seq.readFrame (0, f0));
  ASSERT_TRUE (seq.readFrame (1, f1));
  // The bin's inside, which both cameras see: 30 x 30 cm about its centre, from 10 cm below the
  // nominal bottom (the views disagree in height) to 15 cm above it.
  const Eigen::Vector3f lo = kBinBottom + Eigen::Vector3f (-0.15f, -0.15f, -0.1f);
  const Eigen::Vector3f hi = kBinBottom + Eigen::Vector3f (0.15f, 0.15f, 0.15f);
  const auto w0 = worldPoints (f0, lo, hi), w1 = worldPoints (f1, lo, hi);
  ASSERT_GT (w0->size (), 10000u);
  ASSERT_GT (w1->size (), 10000u);
  pcl::KdTreeFLANN<pcl::PointXYZ> tree0, tree1;
  tree0.setInputCloud (w0);
  tree1.setInputCloud (w1);
  // Every 4th point: the medians of ~10^4 distances.
  const float d10 = medianNearestDistance (tree0, *w1, Eigen::Vector3f::Zero (), 4);
  const float d01 = medianNearestDistance (tree1, *w0, Eigen::Vector3f::Zero (), 4);
  // Measured 74 mm and 76 mm: the views overlap in the bin, but the cell's calibration puts
  // camera 1 about 8 cm above camera 0 (see the offset below); bound 100 mm.
  EXPECT_LT (d10, 0.1f) << "view 1 -> view 0: " << d10 * 1000.f << " mm";
  EXPECT_LT (d01, 0.1f) << "view 0 -> view 1: " << d01 * 1000.f << " mm";
  // Up to that vertical offset the views agree: intrinsics, depth scale and rotations fit.
  // Measured: best offset 80 mm (residual 7.8 mm) over 0..150 mm in 10 mm steps; bounds 15 mm
  // residual, offset within [60, 110] mm.
  float best = std::numeric_limits<float>::infinity (), best_dz = 0.f;
  for (int step = 0; step <= 15; ++step)
  {
    const float dz = 0.01f * step;
    const float d = medianNearestDistance (tree0, *w1, Eigen::Vector3f (0.f, 0.f, -dz), 8); // every 8th point
    if (d < best)
    {
      best = d;
      best_dz = dz;
    }
  }
  RecordProperty ("camera_1_height_offset_mm", std::to_string (best_dz * 1000.f));
  EXPECT_LT (best, 0.015f) << "at an offset of " << best_dz * 1000.f << " mm";
  EXPECT_GT (best_dz, 0.06f);
  EXPECT_LT (best_dz, 0.11f);
  // A control: view 1 placed with camera 0's pose lands elsewhere (measured 190 mm).
  pcl::SensorFrame wrong = f1;
  wrong.camera_to_map = f0.camera_to_map;
  const auto ww
    = worldPoints (wrong, lo - Eigen::Vector3f::Constant (1.f), hi + Eigen::Vector3f::Constant (1.f));
  const float control = medianNearestDistance (tree0, *ww, Eigen::Vector3f::Zero (), 16);
  EXPECT_GT (control, 0.15f);
}

TEST (CameraRig, BinBackgroundsShowTheEmptyBinBottom)
{
  PCL_GE_REQUIRE_DATA (kBin);
  pcl::FrameSequence seq;
  ASSERT_TRUE (seq.openDepthDirectory (pcl_ge_test::dataPath (kBin), 10000.f)) << seq.getLastError ();
  for (int c = 0; c < 2; ++c)
  {
    ASSERT_TRUE (seq.hasBackground (c));
    pcl::SensorFrame b, f;
    ASSERT_TRUE (seq.readBackground (c, b)) << seq.getLastError ();
    ASSERT_TRUE (seq.readFrame (c, f));
    EXPECT_EQ (b.camera, c);
    EXPECT_EQ (fs::path (b.source_path).filename (), "background-" + std::to_string (c) + ".depth.png");
    EXPECT_TRUE (b.has_pose);
    EXPECT_TRUE (b.camera_to_map.isApprox (f.camera_to_map, 1e-6f)) << "the same camera";
    EXPECT_FLOAT_EQ (b.intrinsics.fx, f.intrinsics.fx);
    // The empty bin's bottom about its centre lies at the world height bin-position.txt gives.
    const auto bottom = worldPoints (b, kBinBottom + Eigen::Vector3f (-0.1f, -0.1f, -0.08f),
                                     kBinBottom + Eigen::Vector3f (0.1f, 0.1f, 0.08f));
    ASSERT_GT (bottom->size (), 1000u) << "camera " << c;
    std::vector<float> z;
    for (const auto& p : *bottom)
      z.push_back (p.z);
    // Measured -0.267 m (camera 0) and -0.185 m (camera 1) against -0.22 m: the calibration's
    // height offset between the cameras (BinViewsMeetInTheWorldFrame); bound 60 mm.
    EXPECT_NEAR (median (z), kBinBottom.z (), 0.06f) << "camera " << c;
  }
  pcl::SensorFrame none;
  EXPECT_FALSE (seq.readBackground (2, none));
  EXPECT_NE (seq.getLastError ().find ("camera 2 has no background"), std::string::npos)
    << seq.getLastError ();
}

TEST (CameraRig, BinThroughSequenceFrameSource)
{
  PCL_GE_REQUIRE_DATA (kBin);
  auto source = pcl::SequenceFrameSource::depthDirectory (pcl_ge_test::dataPath (kBin), 10000.f);
  ASSERT_TRUE (source->open ()) << source->getLastError ();
  EXPECT_EQ (source->size (), 2u);
  EXPECT_TRUE (source->hasPoses ());
  pcl::SensorFrame f;
  int n = 0;
  while (source->next (f))
  {
    EXPECT_TRUE (source->hasBackground (f.camera));
    pcl::SensorFrame b;
    EXPECT_TRUE (source->readBackground (f.camera, b)) << source->getLastError ();
    EXPECT_EQ (b.cloud->width, f.cloud->width);
    ++n;
  }
  EXPECT_TRUE (source->getLastError ().empty ()) << source->getLastError ();
  EXPECT_EQ (n, 2);
}

// ------------------------------------------------------------------ synthetic directories

TEST (CameraRig, IntrinsicsPrecedenceAndPerFrameImageSizes)
{
  const std::string dir = scratchDir ("precedence");
  // Two frames of different sizes, each with its own K; constant depth 1 m.
  ASSERT_TRUE (pcl::writeDepthPNG (dir + "/frame-0.depth.png", pcl::RawDepthImage (20, 16, 1000)));
  ASSERT_TRUE (pcl::writeDepthPNG (dir + "/frame-1.depth.png", pcl::RawDepthImage (40, 32, 1000)));
  const pcl::CameraIntrinsics k0 (40.f, 41.f, 9.5f, 7.5f, 20, 16), k1 (80.f, 82.f, 19.5f, 15.5f, 40, 32);
  ASSERT_TRUE (pcl::writeIntrinsicsMatrixFile (dir + "/frame-0.intrinsics.txt", k0));
  ASSERT_TRUE (pcl::writeIntrinsicsMatrixFile (dir + "/frame-1.intrinsics.txt", k1, true)); // with the size
  const pcl::CameraIntrinsics given (30.f, 30.f, 9.5f, 7.5f, 20, 16);

  pcl::FrameSequence seq;
  ASSERT_TRUE (seq.openDepthDirectory (dir, given, 1000.f)) << seq.getLastError ();
  EXPECT_EQ (seq.numFramesWithIntrinsicsFiles (), 2u);
  pcl::SensorFrame f;
  ASSERT_TRUE (seq.readFrame (1, f)) << seq.getLastError ();
  EXPECT_EQ (f.cloud->width, 40u);
  EXPECT_EQ (f.cloud->height, 32u);
  EXPECT_EQ (f.intrinsics.width, 40);
  EXPECT_FLOAT_EQ (f.intrinsics.fy, 82.f);
  EXPECT_EQ (f.camera, -1) << "no camera files: not a rig";
  // Pixel (u, v) at depth 1 m: ((u - cx) / fx, (v - cy) / fy, 1).
  EXPECT_FLOAT_EQ ((*f.cloud) (39, 0).x, (39.f - 19.5f) / 80.f);
  EXPECT_FLOAT_EQ ((*f.cloud) (39, 0).y, (0.f - 15.5f) / 82.f);
  ASSERT_TRUE (seq.readFrame (0, f));
  EXPECT_EQ (f.cloud->width, 20u);
  EXPECT_FLOAT_EQ (f.intrinsics.fx, 40.f) << "the frame's file wins over the given intrinsics";
  EXPECT_FLOAT_EQ ((*f.cloud) (0, 15).y, (15.f - 7.5f) / 41.f);

  // Without its file frame 0 takes the given intrinsics.
  fs::remove (dir + "/frame-0.intrinsics.txt");
  ASSERT_TRUE (seq.openDepthDirectory (dir, given, 1000.f)) << seq.getLastError ();
  EXPECT_EQ (seq.numFramesWithIntrinsicsFiles (), 1u);
  ASSERT_TRUE (seq.readFrame (0, f));
  EXPECT_FLOAT_EQ (f.intrinsics.fx, 30.f);
  EXPECT_TRUE (f.intrinsics_path.empty ());
  // ... and with none given, it has none: an error naming the frame and the files looked for.
  EXPECT_FALSE (seq.openDepthDirectory (dir, 1000.f));
  EXPECT_NE (seq.getLastError ().find ("frame-0.depth.png has no intrinsics"), std::string::npos)
    << seq.getLastError ();
  EXPECT_NE (seq.getLastError ().find ("frame-0.intrinsics.txt"), std::string::npos) << seq.getLastError ();
  // The given intrinsics do not fit frame 1's size once its file is gone.
  fs::remove (dir + "/frame-1.intrinsics.txt");
  ASSERT_TRUE (seq.openDepthDirectory (dir, given, 1000.f)) << seq.getLastError ();
  EXPECT_FALSE (seq.readFrame (1, f));
  EXPECT_NE (seq.getLastError ().find ("40 x 32 but the intrinsics are for 20 x 16"), std::string::npos)
    << seq.getLastError ();
}

TEST (CameraRig, CameraFilesBackgroundsAndFramePrefix)
{
  const std::string dir = scratchDir ("rig");
  const pcl::CameraIntrinsics k3 (40.f, 40.f, 9.5f, 7.5f, 20, 16), own (50.f, 50.f, 10.f, 8.f, 20, 16);
  ASSERT_TRUE (pcl::writeIntrinsicsMatrixFile (dir + "/camera-3.intrinsics.txt", k3));
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();
  pose.translation () = Eigen::Vector3f (1.f, -2.f, 0.5f);
  ASSERT_TRUE (pcl::writePoseMatrixFile (dir + "/camera-3.pose.txt", pose));
  ASSERT_TRUE (pcl::writeDepthPNG (dir + "/input-3.depth.png", pcl::RawDepthImage (20, 16, 2000)));
  ASSERT_TRUE (pcl::writeDepthPNG (dir + "/later-3.depth.png", pcl::RawDepthImage (20, 16, 2500)));
  ASSERT_TRUE (pcl::writeDepthPNG (dir + "/background-3.depth.png", pcl::RawDepthImage (20, 16, 3000)));
  ASSERT_TRUE (pcl::writeDepthPNG (dir + "/heightmap.depth.png", pcl::RawDepthImage (7, 5, 100)));
  ASSERT_TRUE (pcl::writeIntrinsicsMatrixFile (dir + "/later-3.intrinsics.txt", own));

  pcl::FrameSequence seq;
  ASSERT_TRUE (seq.openDepthDirectory (dir, 1000.f)) << seq.getLastError ();
  ASSERT_EQ (seq.size (), 2u) << "input-3 and later-3; not the background, not the height map";
  pcl::SensorFrame f;
  ASSERT_TRUE (seq.readFrame (0, f)); // input-3: camera 3's files
  EXPECT_EQ (fs::path (f.source_path).filename (), "input-3.depth.png");
  EXPECT_EQ (f.camera, 3);
  EXPECT_FLOAT_EQ (f.intrinsics.fx, 40.f);
  EXPECT_TRUE (f.camera_to_map.isApprox (pose));
  ASSERT_TRUE (seq.readFrame (1, f)); // later-3: its own file wins over the camera's
  EXPECT_FLOAT_EQ (f.intrinsics.fx, 50.f);
  EXPECT_EQ (f.camera, 3);
  pcl::SensorFrame b;
  ASSERT_TRUE (seq.readBackground (3, b)) << seq.getLastError ();
  EXPECT_FLOAT_EQ ((*b.cloud) (0, 0).z, 3.f);
  EXPECT_FLOAT_EQ (b.intrinsics.fx, 40.f);
  EXPECT_TRUE (b.has_pose);

  seq.setFramePrefix ("later-");
  ASSERT_TRUE (seq.openDepthDirectory (dir, 1000.f)) << seq.getLastError ();
  ASSERT_EQ (seq.size (), 1u);
  EXPECT_EQ (fs::path (seq.framePath (0)).filename (), "later-3.depth.png");
  seq.setFramePrefix ("nothing-");
  EXPECT_FALSE (seq.openDepthDirectory (dir, 1000.f));
  EXPECT_NE (seq.getLastError ().find ("starting with 'nothing-'"), std::string::npos) << seq.getLastError ();
}

TEST (CameraRig, CorruptOrMismatchedIntrinsicsFilesAreClearErrors)
{
  const std::string dir = scratchDir ("bad_intrinsics");
  ASSERT_TRUE (pcl::writeDepthPNG (dir + "/frame-0.depth.png", pcl::RawDepthImage (320, 240, 1000)));
  const std::string file = dir + "/frame-0.intrinsics.txt";
  struct Case
  {
    std::string text, expected;
  };
  const Case cases[] = {
    {"", "0 rows of numbers"},
    {"600 0 160\n0 600 120\n", "2 rows of numbers"},
    {"600 0 160\n0 600 x\n0 0 1\n", ":2: 'x' is not a finite number"},
    {"600 0 160 1\n0 600 120\n0 0 1\n", "row 1 of K has 4 numbers"},
    {"600 0 160\n0 600 120\n0 1 1\n", "not a pinhole camera matrix"},
    {"600 3 160\n0 600 120\n0 0 1\n", "skew 3"},
    {"-600 0 160\n0 600 120\n0 0 1\n", "focal lengths"},
    {"600 0 160\n0 600 120\n0 0 1\n640\n", "'width height'"},
    {"600 0 160\n0 600 nan\n0 0 1\n", "'nan' is not a finite number"},
  };
  pcl::FrameSequence seq;
  for (const auto& c : cases)
  {
    writeText (file, c.text);
    EXPECT_FALSE (seq.openDepthDirectory (dir, 1000.f)) << c.text;
    EXPECT_NE (seq.getLastError ().find (c.expected), std::string::npos)
      << "'" << c.text << "': expected '" << c.expected << "' in: " << seq.getLastError ();
    EXPECT_NE (seq.getLastError ().find ("frame-0.intrinsics.txt"), std::string::npos) << seq.getLastError ();
  }
  // The bin camera's K (640 x 480) on a 320 x 240 image: the principal point gives it away.
  {
    std::ifstream in (pcl_ge_test::dataPath (kBin) + "/camera-0.intrinsics.txt");
    std::ofstream (file) << (in ? std::string ((std::istreambuf_iterator<char> (in)), {})
                                : std::string ("619.87 0 314.24\n0 619.87 238.91\n0 0 1\n"));
  }
  EXPECT_FALSE (seq.openDepthDirectory (dir, 1000.f));
  EXPECT_NE (seq.getLastError ().find ("far from the centre of the 320 x 240 image"), std::string::npos)
    << seq.getLastError ();
  // A file with a size must match the image exactly.
  writeText (file, "300 0 160\n0 300 120\n0 0 1\n640 480\n");
  EXPECT_FALSE (seq.openDepthDirectory (dir, 1000.f));
  EXPECT_NE (seq.getLastError ().find ("for 640 x 480 images, the image is 320 x 240"), std::string::npos)
    << seq.getLastError ();
  // Comments and blank lines are fine; the round trip keeps every value.
  writeText (file, "# K of frame 0\n300 0 160.5\n\n0 301 119.5\n0 0 1\n");
  ASSERT_TRUE (seq.openDepthDirectory (dir, 1000.f)) << seq.getLastError ();
  pcl::CameraIntrinsics k;
  ASSERT_TRUE (pcl::readIntrinsicsMatrixFile (file, k));
  EXPECT_EQ (k.width, 0) << "no size line";
  const pcl::CameraIntrinsics written (612.345678f, 613.5f, 317.25f, 241.125f, 640, 480);
  ASSERT_TRUE (pcl::writeIntrinsicsMatrixFile (file, written, true));
  ASSERT_TRUE (pcl::readIntrinsicsMatrixFile (file, k));
  EXPECT_EQ (k.fx, written.fx);
  EXPECT_EQ (k.fy, written.fy);
  EXPECT_EQ (k.cx, written.cx);
  EXPECT_EQ (k.cy, written.cy);
  EXPECT_EQ (k.width, 640);
  EXPECT_EQ (k.height, 480);
  EXPECT_FALSE (pcl::readIntrinsicsMatrixFile (dir + "/missing.txt", k));
}
