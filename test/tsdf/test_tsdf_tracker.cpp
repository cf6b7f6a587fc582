// TSDFTracker: trajectory accuracy on a simulated hand-held sequence and on the first real
// 7-Scenes frames (ATE after a rigid Horn/Umeyama alignment, written here from the math), both
// formulations, and bad input (too few pixels, all NaN, a jump, another size): reported with
// the frame number, the map untouched, tracking recovered afterwards.
#include <pcl_grasp_envelope/io/frame_sequence.h>
#include <pcl_grasp_envelope/io/pose_io.h>
#include <pcl_grasp_envelope/simulation/scene_simulator.h>
#include <pcl_grasp_envelope/tsdf/multi_tsdf_map.h>
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>
#include <pcl_grasp_envelope/tsdf/tsdf_tracker.h>

#include <pcl/exceptions.h>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>
#include <sys/wait.h>
#include <vector>

#include "support/test_data_path.h"

namespace
{

const pcl::CameraIntrinsics kKinect7Scenes (585.f, 585.f, 320.f, 240.f, 640, 480);

pcl::ProjectiveFrame
toFrame (const pcl::PointCloud<pcl::PointXYZRGBL>& cloud, const pcl::CameraIntrinsics& k)
{
  pcl::ProjectiveFrame f;
  EXPECT_TRUE (pcl::ProjectiveFrame::fromOrganizedCloud (cloud, f, pcl::ProjectiveFrame::DEPTH_ONLY));
  f.intrinsics = k;
  return f;
}

// RMSE of the positions after the rigid motion (no scale) that best maps the estimate onto
// the ground truth: Umeyama's closed form (Horn's for the rotation).
double
absoluteTrajectoryError (const std::vector<Eigen::Isometry3f>& estimate,
                         const std::vector<Eigen::Isometry3f>& truth)
{
  const Eigen::Index n = static_cast<Eigen::Index> (estimate.size ());
  Eigen::Matrix3Xd a (3, n), b (3, n);
  for (Eigen::Index i = 0; i < n; ++i)
  {
    a.col (i) = estimate[i].translation ().cast<double> ();
    b.col (i) = truth[i].translation ().cast<double> ();
  }
  const Eigen::Matrix4d t = Eigen::umeyama (a, b, false);
  double sum = 0.0;
  for (Eigen::Index i = 0; i < n; ++i)
    sum += ((t.topLeftCorner<3, 3> () * a.col (i) + t.topRightCorner<3, 1> ()) - b.col (i)).squaredNorm ();
  return std::sqrt (sum / static_cast<double> (n));
}

// Every voxel and evidence bit of a volume, folded (FNV-1a): equal before and after means no
// frame touched the map.
std::uint64_t
volumeChecksum (const pcl::SparseTSDFVolume& volume)
{
  std::uint64_t h = 1469598103934665603ull;
  const auto mix = [&h] (std::uint64_t x)
  {
    h ^= x;
    h *= 1099511628211ull;
  };
  auto blocks = volume.getBlockIndices ();
  std::sort (blocks.begin (), blocks.end (),
             [] (const Eigen::Vector3i& p, const Eigen::Vector3i& q)
             { return std::lexicographical_compare (p.data (), p.data () + 3, q.data (), q.data () + 3); });
  for (const auto& b : blocks)
  {
    const pcl::TSDFBlock* block = volume.findBlock (b);
    for (int i = 0; i < pcl::TSDFBlock::kVoxels; ++i)
    {
      mix (static_cast<std::uint16_t> (block->sdf[i]));
      mix (block->weight[i]);
    }
    for (auto e : block->evidence)
      mix (e);
  }
  mix (volume.numBlocks ());
  mix (volume.numFreeBlocks ());
  return h;
}

pcl::SparseTSDFVolume::Ptr
makeVolume (float voxel)
{
  pcl::SparseTSDFVolume::Parameters p;
  p.voxel_size = voxel;
  p.truncation_distance = 4.f * voxel;
  return std::make_shared<pcl::SparseTSDFVolume> (p);
}

struct TrackedRun
{
  std::vector<Eigen::Isometry3f> estimate, truth;
  std::size_t lost = 0;
  double ate = 0.0;
  double track_ms = 0.0, integrate_ms = 0.0; // totals (printed, never asserted)
};

// Tracks and fuses frames (integrating only tracked ones), starting at the first true pose.
template <typename Next>
TrackedRun
trackSequence (pcl::TSDFTrackingMethod method, std::size_t n, float voxel, Next&& next)
{
  TrackedRun run;
  const auto volume = makeVolume (voxel);
  pcl::TSDFTracker tracker;
  tracker.setMethod (method);
  tracker.setInputVolume (volume);
  for (std::size_t i = 0; i < n; ++i)
  {
    pcl::ProjectiveFrame f;
    Eigen::Isometry3f truth;
    next (i, f, truth);
    if (i == 0)
      tracker.setInitialPose (truth);
    pcl::TSDFTrackingResult r;
    const auto t0 = std::chrono::steady_clock::now ();
    const bool tracked = tracker.track (f, r);
    run.track_ms
      += std::chrono::duration<double, std::milli> (std::chrono::steady_clock::now () - t0).count ();
    if (!tracked)
    {
      ++run.lost;
      continue;
    }
    f.camera_to_map = r.camera_to_map;
    const auto t1 = std::chrono::steady_clock::now ();
    EXPECT_TRUE (volume->integrate (f)) << volume->getLastError ();
    run.integrate_ms
      += std::chrono::duration<double, std::milli> (std::chrono::steady_clock::now () - t1).count ();
    run.estimate.push_back (r.camera_to_map);
    run.truth.push_back (truth);
  }
  run.ate = absoluteTrajectoryError (run.estimate, run.truth);
  return run;
}

pcl::SimulatedScene
handheldScene (int frames, std::uint64_t seed)
{
  pcl::SceneSimulator sim;
  sim.setCameraMode (pcl::SimulatedCameraMode::HANDHELD);
  sim.setNumFrames (frames);
  sim.setSeed (seed);
  pcl::SimulatedScene scene;
  EXPECT_TRUE (sim.compute (scene)) << sim.getLastError ();
  return scene;
}

const char*
methodName (pcl::TSDFTrackingMethod m)
{
  return m == pcl::TSDFTrackingMethod::SDF ? "sdf" : "point-to-plane";
}

} // namespace

// ------------------------------------------------------------------ trajectory accuracy
TEST (TSDFTracker, SimulatedHandheldTrajectory)
{
  // 20 frames of the hand-held arc (Xtion noise model on), shelf scene, seed 1.
  const pcl::SimulatedScene scene = handheldScene (20, 1);
  ASSERT_EQ (scene.frames.size (), 20u);
  for (auto method : {pcl::TSDFTrackingMethod::SDF, pcl::TSDFTrackingMethod::POINT_TO_PLANE})
  {
    const TrackedRun run = trackSequence (method, scene.frames.size (), 0.01f,
                                          [&] (std::size_t i, pcl::ProjectiveFrame& f, Eigen::Isometry3f& t)
                                          {
                                            f = toFrame (*scene.frames[i].cloud, scene.intrinsics);
                                            t = scene.frames[i].camera_to_map;
                                          });
    std::cout << "simulated hand-held, 20 frames, " << methodName (method) << ": ATE " << run.ate * 1000
              << " mm, " << run.lost << " lost; tracking " << run.track_ms / 20 << " ms/frame, integration "
              << run.integrate_ms / 20 << " ms/frame\n";
    EXPECT_EQ (run.lost, 0u) << methodName (method);
    // Measured 1.7 mm (SDF) and 1.0 mm (point-to-plane) over 30 frames, 1.5 / 0.9 mm over these 20;
    // 5 mm leaves room for the noise model and for changes of the defaults.
    EXPECT_LT (run.ate, 0.005) << methodName (method);
  }
}

TEST (TSDFTracker, RedKitchenFirst30Frames)
{
  PCL_GE_REQUIRE_DATA ("7scenes_redkitchen/frames");
  pcl::FrameSequence seq;
  seq.setMaxFrames (30);
  ASSERT_TRUE (
    seq.openDepthDirectory (pcl_ge_test::dataPath ("7scenes_redkitchen/frames"), kKinect7Scenes, 1000.f))
    << seq.getLastError ();
  ASSERT_EQ (seq.size (), 30u);
  std::vector<pcl::SensorFrame> frames (30);
  for (std::size_t i = 0; i < 30; ++i)
    ASSERT_TRUE (seq.readFrame (i, frames[i])) << seq.getLastError ();
  // The default formulation (the point-to-plane one re-meshes the model every frame: slow here;
  // the simulated arc runs both).
  for (auto method : {pcl::TSDFTrackerParameters ().method})
  {
    const TrackedRun run = trackSequence (method, frames.size (), 0.01f,
                                          [&] (std::size_t i, pcl::ProjectiveFrame& f, Eigen::Isometry3f& t)
                                          {
                                            f = toFrame (*frames[i].cloud, frames[i].intrinsics);
                                            t = frames[i].camera_to_map;
                                          });
    std::cout << "7scenes redkitchen, 30 frames at 10 Hz, " << methodName (method) << ": ATE "
              << run.ate * 1000 << " mm, " << run.lost << " lost; tracking " << run.track_ms / 30
              << " ms/frame, integration " << run.integrate_ms / 30 << " ms/frame\n";
    EXPECT_EQ (run.lost, 0u) << methodName (method);
    // Measured 7.7 mm against the sequence's own poses (which
    // come from a KinectFusion reconstruction); 15 mm leaves room.
    EXPECT_LT (run.ate, 0.015) << methodName (method);
  }
}

// ------------------------------------------------------------------ bad input
TEST (TSDFTracker, BadFramesAreReportedNotIntegratedAndTrackingRecovers)
{
  pcl::SceneSimulator sim;
  sim.setCameraMode (pcl::SimulatedCameraMode::HANDHELD);
  sim.setNumFrames (12);
  pcl::SimulatedScene scene;
  ASSERT_TRUE (sim.compute (scene)) << sim.getLastError ();
  const auto volume = makeVolume (0.01f);
  pcl::TSDFTracker tracker;
  tracker.setInputVolume (volume);
  tracker.setInitialPose (scene.frames[0].camera_to_map);
  std::size_t frame_number = 0;
  const auto trackAndFuse = [&] (pcl::ProjectiveFrame f, pcl::TSDFTrackingResult& r)
  {
    const bool ok = tracker.track (f, r);
    EXPECT_EQ (r.frame, frame_number++);
    if (ok)
    {
      f.camera_to_map = r.camera_to_map;
      EXPECT_TRUE (volume->integrate (f)) << volume->getLastError ();
    }
    return ok;
  };
  pcl::TSDFTrackingResult r;
  for (std::size_t i = 0; i < 6; ++i)
    ASSERT_TRUE (trackAndFuse (toFrame (*scene.frames[i].cloud, scene.intrinsics), r))
      << tracker.getLastError ();
  const std::uint64_t before = volumeChecksum (*volume);
  const std::uint64_t modifications = volume->modificationCount ();
  const pcl::ProjectiveFrame good = toFrame (*scene.frames[6].cloud, scene.intrinsics);

  const auto expectLost = [&] (const pcl::ProjectiveFrame& f, const std::string& what)
  {
    const std::size_t expected = frame_number;
    EXPECT_FALSE (trackAndFuse (f, r)) << what;
    EXPECT_FALSE (r.isTracked ()) << what;
    EXPECT_EQ (r.frame, expected) << what;
    EXPECT_FALSE (r.reason.empty ()) << what;
    EXPECT_NE (tracker.getLastError ().find ("frame " + std::to_string (expected)), std::string::npos)
      << what << ": " << tracker.getLastError ();
    EXPECT_EQ (volumeChecksum (*volume), before) << what;
    EXPECT_EQ (volume->modificationCount (), modifications) << what;
    std::cout << what << ": " << tracker.getLastError () << "\n";
  };

  // A jump: the camera 0.5 m to the side and turned by 0.5 rad, delivered as the next frame.
  {
    Eigen::Isometry3f jumped = scene.frames[6].camera_to_map;
    jumped.translate (Eigen::Vector3f (0.5f, 0.f, 0.f));
    jumped.rotate (Eigen::AngleAxisf (0.5f, Eigen::Vector3f::UnitY ()));
    pcl::PointCloud<pcl::PointXYZRGBL> cloud;
    ASSERT_TRUE (sim.renderFrame (scene, jumped, 100, cloud)) << sim.getLastError ();
    expectLost (toFrame (cloud, scene.intrinsics), "jump");
    EXPECT_TRUE (r.status == pcl::TSDFTrackingStatus::LOST_MOTION
                 || r.status == pcl::TSDFTrackingStatus::LOST_RESIDUAL
                 || r.status == pcl::TSDFTrackingStatus::LOST_INLIERS
                 || r.status == pcl::TSDFTrackingStatus::LOST_TOO_FEW_POINTS)
      << pcl::trackingStatusName (r.status);
  }
  // Too few valid pixels: 50 of the good frame's.
  {
    pcl::ProjectiveFrame f = good;
    std::size_t kept = 0;
    for (float& z : f.depth)
      if (std::isfinite (z) && kept++ >= 50)
        z = std::numeric_limits<float>::quiet_NaN ();
    expectLost (f, "too few valid pixels");
    EXPECT_EQ (r.status, pcl::TSDFTrackingStatus::LOST_TOO_FEW_POINTS);
    EXPECT_EQ (r.valid_points, 50u);
  }
  // All NaN.
  {
    pcl::ProjectiveFrame f = good;
    std::fill (f.depth.begin (), f.depth.end (), std::numeric_limits<float>::quiet_NaN ());
    expectLost (f, "all NaN");
    EXPECT_EQ (r.status, pcl::TSDFTrackingStatus::LOST_TOO_FEW_POINTS);
    EXPECT_EQ (r.valid_points, 0u);
  }
  // Another size: every second pixel of the good frame, with matching intrinsics (valid in itself).
  {
    pcl::ProjectiveFrame f;
    f.width = good.width / 2;
    f.height = good.height / 2;
    for (int v = 0; v < f.height; ++v)
      for (int u = 0; u < f.width; ++u)
        f.depth.push_back (
          good.depth[static_cast<std::size_t> (2 * u) + static_cast<std::size_t> (good.width) * 2 * v]);
    const pcl::CameraIntrinsics& k = scene.intrinsics;
    f.intrinsics = pcl::CameraIntrinsics (k.fx / 2, k.fy / 2, k.cx / 2, k.cy / 2, f.width, f.height);
    ASSERT_TRUE (f.isValid ());
    expectLost (f, "another size");
    EXPECT_EQ (r.status, pcl::TSDFTrackingStatus::LOST_INVALID_FRAME);
    EXPECT_NE (r.reason.find ("320 x 240"), std::string::npos) << r.reason;
  }
  EXPECT_EQ (tracker.getConsecutiveLost (), 4u);

  // Good frames again: tracked from the last good pose, close to the truth.
  for (std::size_t i = 6; i < 12; ++i)
  {
    ASSERT_TRUE (trackAndFuse (toFrame (*scene.frames[i].cloud, scene.intrinsics), r))
      << "frame " << i << ": " << tracker.getLastError ();
    const Eigen::Isometry3f error = scene.frames[i].camera_to_map.inverse () * r.camera_to_map;
    // Measured below 3 mm on this arc; 1 cm leaves room for the noise model.
    EXPECT_LT (error.translation ().norm (), 0.01f) << "frame " << i;
    EXPECT_TRUE (tracker.getLastError ().empty ());
  }
  EXPECT_EQ (tracker.getConsecutiveLost (), 0u);
}

TEST (TSDFTracker, NoModelAndBadParametersAreErrors)
{
  pcl::TSDFTracker tracker;
  pcl::ProjectiveFrame f;
  f.width = 4;
  f.height = 4;
  f.depth.assign (16, 1.f);
  f.intrinsics = pcl::CameraIntrinsics (4.f, 4.f, 1.5f, 1.5f, 4, 4);
  pcl::TSDFTrackingResult r;
  EXPECT_FALSE (tracker.track (f, r));
  EXPECT_NE (tracker.getLastError ().find ("no model"), std::string::npos) << tracker.getLastError ();
  pcl::TSDFTrackerParameters p;
  p.pyramid_levels = 0;
  EXPECT_THROW (pcl::TSDFTracker t (p), pcl::BadArgumentException);
  p = pcl::TSDFTrackerParameters ();
  p.iterations = {};
  EXPECT_THROW (tracker.setParameters (p), pcl::BadArgumentException);
}

// ------------------------------------------------------------------ semantic map
TEST (TSDFTracker, TracksAgainstTheBackgroundAndTheObjectsOfAMultiMap)
{
  const pcl::SimulatedScene scene = handheldScene (12, 2);
  ASSERT_EQ (scene.frames.size (), 12u);
  const auto map = std::make_shared<pcl::MultiTSDFMap> ();
  pcl::TSDFTracker tracker;
  tracker.setInputMap (map);
  tracker.setInitialPose (scene.frames[0].camera_to_map);
  std::vector<Eigen::Isometry3f> estimate, truth;
  for (const auto& sf : scene.frames)
  {
    pcl::ProjectiveFrame f;
    ASSERT_TRUE (pcl::ProjectiveFrame::fromOrganizedCloud (*sf.cloud, f, pcl::ProjectiveFrame::LABELS));
    f.intrinsics = scene.intrinsics;
    pcl::TSDFTrackingResult r;
    ASSERT_TRUE (tracker.track (f, r)) << tracker.getLastError ();
    f.camera_to_map = r.camera_to_map;
    ASSERT_TRUE (map->integrate (f)) << map->getLastError ();
    estimate.push_back (r.camera_to_map);
    truth.push_back (sf.camera_to_map);
  }
  EXPECT_GE (map->numInstances (), 3u);
  const double ate = absoluteTrajectoryError (estimate, truth);
  std::cout << "simulated hand-held (seed 2), 12 frames, semantic map: ATE " << ate * 1000 << " mm\n";
  // Measured 0.8 mm; 5 mm leaves room for the noise model.
  EXPECT_LT (ate, 0.005);
}

// ------------------------------------------------------------------ pcl_ge_fuse
TEST (TSDFTracker, PclGeFuseTracksAndWritesTheTrajectory)
{
  PCL_GE_REQUIRE_DATA ("7scenes_redkitchen/frames");
  const std::string dir = pcl_ge_test::scratchDirectory ("tsdf_tracker", "fuse");
  const std::string poses = dir + "/poses.txt", log = dir + "/log.txt";
  const std::string command = std::string (PCL_GE_BINARY_DIR) + "/bin/pcl_ge_fuse --depth-dir "
                              + pcl_ge_test::dataPath ("7scenes_redkitchen/frames")
                              + " --intrinsics 585 585 320 240 --max-frames 10 --track -q --poses-out "
                              + poses + " -o " + dir + "/kitchen > " + log + " 2>&1";
  const int raw = std::system (command.c_str ());
  std::ifstream in (log);
  std::stringstream output;
  output << in.rdbuf ();
  ASSERT_TRUE (WIFEXITED (raw) && WEXITSTATUS (raw) == 0) << output.str ();
  EXPECT_NE (output.str ().find ("10 of 10 frames tracked, 0 lost"), std::string::npos) << output.str ();
  std::vector<pcl::StampedPose> trajectory;
  ASSERT_TRUE (pcl::readTUMPoses (poses, trajectory));
  ASSERT_EQ (trajectory.size (), 10u);
  pcl::FrameSequence seq;
  seq.setMaxFrames (10);
  ASSERT_TRUE (
    seq.openDepthDirectory (pcl_ge_test::dataPath ("7scenes_redkitchen/frames"), kKinect7Scenes, 1000.f));
  std::vector<Eigen::Isometry3f> estimate, truth;
  pcl::SensorFrame f;
  for (std::size_t i = 0; i < 10; ++i)
  {
    ASSERT_TRUE (seq.readFrame (i, f));
    estimate.push_back (trajectory[i].camera_to_map);
    truth.push_back (f.camera_to_map);
  }
  // The first frame's pose places the map; the others are tracked.
  const Eigen::Isometry3f first = truth[0].inverse () * trajectory[0].camera_to_map;
  EXPECT_LT (first.translation ().norm (), 1e-5f);
  EXPECT_LT (Eigen::AngleAxisf (first.linear ()).angle (), 1e-4f);
  const double ate = absoluteTrajectoryError (estimate, truth);
  std::cout << "pcl_ge_fuse --track, 10 frames: ATE " << ate * 1000 << " mm\n";
  // Measured 2.7 mm (the library test's 30 frames: 7.7 mm); 10 mm leaves room.
  EXPECT_LT (ate, 0.01);
}
