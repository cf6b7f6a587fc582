// The end-to-end pipeline: frame sources (simulator, PCD / depth directories, OpenNI2) and
// their bad inputs.
#include <pcl_grasp_envelope/envelope/grasp_envelope_estimation.h>
#include <pcl_grasp_envelope/io/frame_source.h>
#include <pcl_grasp_envelope/io/openni2_frame_source.h>
#include <pcl_grasp_envelope/io/pose_io.h>
#include <pcl_grasp_envelope/pipeline/grasp_envelope_pipeline.h>
#include <pcl_grasp_envelope/simulation/simulator_frame_source.h>

#include <pcl/kdtree/kdtree_flann.h>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>
#include <string>
#include <support/test_data_path.h>
#include <vector>

namespace fs = std::filesystem;

namespace
{

// A fresh, empty directory under the build tree for one test.
std::string
scratchDir (const std::string& name)
{
  return pcl_ge_test::scratchDirectory ("pipeline", name);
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
  EXPECT_EQ (source.size (), 3u); // robot cameras: three observation poses
  EXPECT_TRUE (source.hasInstanceLabels ());
  EXPECT_TRUE (source.hasPoses ());
  pcl::SensorFrame f;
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
  auto depth
    = pcl::SequenceFrameSource::depthDirectory (dir, pcl::CameraIntrinsics::primeSenseDefault (), 1000.f);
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
  auto depth
    = pcl::SequenceFrameSource::depthDirectory (dir, pcl::CameraIntrinsics::primeSenseDefault (), 1000.f);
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
  writeText (poses, "0 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n"); // 2 lines for 3 frames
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
  pcl::SensorFrame f;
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
  pcl::SensorFrame f;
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

// ----------------------------------------------------------------------------- pipeline

namespace
{

/** Points on every triangle of \a mesh, about \a spacing apart (deterministic barycentric grid),
 * keeping those inside \a region. */
void
sampleMesh (const pcl::IndexedTriangleMesh& mesh, float spacing, const Eigen::AlignedBox3f& region,
            std::vector<Eigen::Vector3f>& points)
{
  for (const auto& t : mesh.triangles)
  {
    const Eigen::Vector3f a = mesh.vertices[t.x ()], b = mesh.vertices[t.y ()], c = mesh.vertices[t.z ()];
    Eigen::AlignedBox3f tb (a);
    tb.extend (b);
    tb.extend (c);
    if (!tb.intersects (region))
      continue;
    const float longest = std::max ({(b - a).norm (), (c - a).norm (), (c - b).norm ()});
    const int n = std::max (1, static_cast<int> (std::ceil (longest / spacing)));
    for (int i = 0; i <= n; ++i)
      for (int j = 0; j <= n - i; ++j)
      {
        const float u = static_cast<float> (i) / n, v = static_cast<float> (j) / n;
        const Eigen::Vector3f p = a + u * (b - a) + v * (c - a);
        if (region.contains (p))
          points.push_back (p);
      }
  }
}

/** Exact check of one posture (docs/architecture.md "gripper solids") against points of the ground truth:
 * no point in the palm, no point under a finger at an opening strictly inside (q_min, q_max).
 * Returns an empty string when free, else the first problem. */
std::string
checkPosture (const pcl::GripperModel& gripper, const Eigen::Isometry3f& gripper_in_map, float q_min,
              float q_max, const std::vector<Eigen::Vector3f>& points)
{
  const Eigen::Isometry3f map_to_gripper = gripper_in_map.inverse ();
  std::vector<pcl::OpeningInterval> intervals;
  for (const auto& pm : points)
  {
    const Eigen::Vector3f p = map_to_gripper * pm;
    if (gripper.palmContains (p))
      return "a ground-truth point lies in the palm";
    // The fingers rotate about the gripper's x axis and span [−w/2, w/2] along it: exact reject.
    if (std::abs (p.x ()) > 0.5f * gripper.getFingerWidth ())
      continue;
    // ... and stay within L and half the thickness of their bases in the y–z plane.
    const float reach = gripper.getFingerLength () + 0.5f * gripper.getFingerThickness () + 1e-3f;
    const float b = gripper.getFingerBaseOffset ();
    if (Eigen::Vector2f (p.y () - b, p.z ()).norm () > reach
        && Eigen::Vector2f (p.y () + b, p.z ()).norm () > reach)
      continue;
    gripper.fingerCoverIntervals (p, 0.f, intervals);
    for (const auto& iv : intervals)
      if (iv.hi > q_min && iv.lo < q_max)
      {
        std::ostringstream s;
        s << "a ground-truth point is under a finger at openings [" << iv.lo << ", " << iv.hi
          << "], inside the envelope's (" << q_min << ", " << q_max << ")";
        return s.str ();
      }
  }
  return "";
}

struct DefaultRun
{
  pcl::SimulatorFrameSource source;
  pcl::GraspEnvelopePipelineResult result;
  bool ok = false;
  std::string error;
};

// The default run, shared by the tests that inspect it (it takes about a second).
const DefaultRun&
defaultRun ()
{
  static DefaultRun* run = []
  {
    auto* r = new DefaultRun;
    pcl::GraspEnvelopePipeline pipeline;
    pcl::GraspEnvelopePipelineParameters p;
    p.cache_directory = (fs::path (PCL_GE_BINARY_DIR) / "cache").string ();
    pipeline.setParameters (p);
    r->ok = pipeline.compute (r->source, r->result);
    r->error = pipeline.getLastError ();
    return r;
  }();
  return *run;
}

} // namespace

TEST (GraspEnvelopePipeline, SimulatorDefaultChoosesTheIntendedTarget)
{
  const DefaultRun& run = defaultRun ();
  ASSERT_TRUE (run.ok) << run.error;
  const auto& scene = *run.source.getScene ();
  EXPECT_TRUE (run.result.labelled);
  EXPECT_EQ (run.result.num_frames, 3u);
  EXPECT_EQ (run.result.target_id, scene.target_id);
  // The fitted primitive sits on the designated object.
  const auto* truth = scene.object (scene.target_id);
  ASSERT_NE (truth, nullptr);
  EXPECT_LT ((run.result.target.center ().head<2> () - truth->primitive.center.head<2> ()).norm (), 0.02f);
  EXPECT_EQ (run.result.target.shape, pcl::PrimitiveShape::CYLINDER); // the default target is a bottle
  EXPECT_NEAR (run.result.target.radius, truth->primitive.radius, 0.01f);
  ASSERT_TRUE (run.result.mesh);
  EXPECT_GT (run.result.mesh->polygons.size (), 1000u);
}

TEST (GraspEnvelopePipeline, EveryStepIsTimed)
{
  const DefaultRun& run = defaultRun ();
  ASSERT_TRUE (run.ok) << run.error;
  std::vector<std::string> names;
  for (const auto& s : run.result.stages)
    names.push_back (s.name);
  // The next-view step runs only when fewer envelopes than asked were found.
  if (!names.empty () && names.back () == "next view")
    names.pop_back ();
  EXPECT_EQ (names, (std::vector<std::string>{"open source", "read frames", "fuse", "mesh", "objects",
                                              "target", "fit primitive", "collision map", "envelopes"}));
  EXPECT_FALSE (run.result.collision_map_origin.empty ());
}

TEST (GraspEnvelopePipeline, SimulatorDefaultEnvelopesAreCollisionFreeOnGroundTruth)
{
  const DefaultRun& run = defaultRun ();
  ASSERT_TRUE (run.ok) << run.error;
  ASSERT_FALSE (run.result.envelopes.empty ()) << run.result.reason;
  EXPECT_GT (run.result.envelopes.front ().quality, 0u);
  const auto& scene = *run.source.getScene ();
  const pcl::GripperModel gripper = pcl::GripperModel::velvetFingers ();

  // Everything the gripper could reach around the target: ground truth at 5 mm (half the map resolution).
  Eigen::AlignedBox3f region;
  for (const auto& e : run.result.envelopes)
    for (const auto& m : e.samples)
    {
      region.extend (m.pose.translation ());
    }
  region.min ().array () -= 0.25f;
  region.max ().array () += 0.25f;
  std::vector<Eigen::Vector3f> points;
  for (const auto& b : scene.background)
    sampleMesh (b.mesh, 0.005f, region, points);
  for (const auto& o : scene.objects)
    sampleMesh (o.mesh, 0.005f, region, points);
  ASSERT_GT (points.size (), 1000u);

  // Only points within the gripper's bounding sphere can touch it.
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& p : points)
    cloud->push_back (pcl::PointXYZ (p.x (), p.y (), p.z ()));
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud (cloud);
  float reach = 0.f;
  for (const auto& c : gripper.palmBox ().corners ())
    reach = std::max (reach, c.norm ());
  reach = std::max (reach, gripper.getFingerBaseOffset () + gripper.getFingerLength ()
                             + 0.5f * (gripper.getFingerWidth () + gripper.getFingerThickness ()))
          + 0.01f;
  std::vector<int> near;
  std::vector<float> d2;
  std::vector<Eigen::Vector3f> local;

  std::size_t checked = 0;
  for (const auto& e : run.result.envelopes)
  {
    EXPECT_EQ (e.quality, e.samples.size ());
    EXPECT_LT (e.q_min, e.q_max);
    for (const auto& m : e.samples)
    {
      const pcl::PointXYZ o (m.pose.translation ().x (), m.pose.translation ().y (),
                             m.pose.translation ().z ());
      tree.radiusSearch (o, reach, near, d2);
      local.clear ();
      for (const int i : near)
        local.push_back (points[static_cast<std::size_t> (i)]);
      const std::string problem = checkPosture (gripper, m.pose, e.q_min, e.q_max, local);
      ASSERT_TRUE (problem.empty ()) << "envelope rank " << e.rank << ", sample (" << m.index[0] << ", "
                                     << m.index[1] << ", " << m.index[2] << "): " << problem;
      ++checked;
    }
  }
  EXPECT_GT (checked, 0u);
}

// The pipeline hands its contact inset to the estimation: the diagnosis records it, and on the
// default scene a deeper inset keeps fewer samples (measured: 569 valid at 3 mm, 478 at 8 mm).
TEST (GraspEnvelopePipeline, ContactInsetReachesTheEstimation)
{
  const DefaultRun& run = defaultRun ();
  ASSERT_TRUE (run.ok) << run.error;
  EXPECT_FLOAT_EQ (run.result.diagnosis.contact_inset, 0.003f);
  pcl::SimulatorFrameSource source;
  pcl::GraspEnvelopePipeline pipeline;
  pcl::GraspEnvelopePipelineParameters p;
  p.cache_directory = (fs::path (PCL_GE_BINARY_DIR) / "cache").string ();
  p.contact_inset = 0.008f;
  pipeline.setParameters (p);
  pcl::GraspEnvelopePipelineResult deep;
  ASSERT_TRUE (pipeline.compute (source, deep)) << pipeline.getLastError ();
  EXPECT_FLOAT_EQ (deep.diagnosis.contact_inset, 0.008f);
  EXPECT_EQ (deep.target_id, run.result.target_id);
  EXPECT_LT (deep.valid_samples, run.result.valid_samples);
  EXPECT_GT (deep.valid_samples, 0u);
}

TEST (GraspEnvelopePipeline, TargetLabelNotFoundIsAnError)
{
  pcl::SimulatorFrameSource source;
  pcl::GraspEnvelopePipeline pipeline;
  pcl::GraspEnvelopePipelineParameters p;
  p.target_selection = pcl::TargetSelection::LABEL;
  p.target_label = 42;
  pipeline.setParameters (p);
  pcl::GraspEnvelopePipelineResult r;
  EXPECT_FALSE (pipeline.compute (source, r));
  EXPECT_NE (pipeline.getLastError ().find ("target label 42 not found"), std::string::npos)
    << pipeline.getLastError ();
  EXPECT_EQ (pipeline.getFailedStep (), pcl::GraspEnvelopePipeline::Step::CHOOSE_TARGET);
  // The library names settings, never a program's flags.
  EXPECT_EQ (pipeline.getLastError ().find ("--"), std::string::npos) << pipeline.getLastError ();
  // The steps before the failed one left their results.
  EXPECT_TRUE (r.labelled);
  EXPECT_EQ (r.objects.size (), 5u);
  ASSERT_TRUE (r.mesh);
  EXPECT_TRUE (r.envelopes.empty ());
}

TEST (GraspEnvelopePipeline, TargetNearEmptySpaceIsAnError)
{
  pcl::SimulatorFrameSource source;
  pcl::GraspEnvelopePipeline pipeline;
  pcl::GraspEnvelopePipelineParameters p;
  p.target_selection = pcl::TargetSelection::NEAR_POINT;
  p.target_point = Eigen::Vector3f (5.f, 5.f, 5.f);
  pipeline.setParameters (p);
  pcl::GraspEnvelopePipelineResult r;
  EXPECT_FALSE (pipeline.compute (source, r));
  EXPECT_NE (pipeline.getLastError ().find ("no object near"), std::string::npos) << pipeline.getLastError ();
  EXPECT_EQ (pipeline.getFailedStep (), pcl::GraspEnvelopePipeline::Step::CHOOSE_TARGET);
  EXPECT_EQ (pipeline.getLastError ().find ("--"), std::string::npos) << pipeline.getLastError ();
}

TEST (GraspEnvelopePipeline, TargetNearPointPicksThatObject)
{
  pcl::SimulatorFrameSource source;
  ASSERT_TRUE (source.open ());
  const auto scene = source.getScene ();
  ASSERT_GE (scene->objects.size (), 2u);
  const auto& other = scene->objects[1];
  pcl::GraspEnvelopePipeline pipeline;
  pcl::GraspEnvelopePipelineParameters p;
  p.target_selection = pcl::TargetSelection::NEAR_POINT;
  p.target_point = other.primitive.center;
  p.cache_directory = (fs::path (PCL_GE_BINARY_DIR) / "cache").string ();
  pipeline.setParameters (p);
  pcl::GraspEnvelopePipelineResult r;
  pcl::SimulatorFrameSource fresh;
  ASSERT_TRUE (pipeline.compute (fresh, r)) << pipeline.getLastError ();
  EXPECT_EQ (r.target_id, other.id);
}

TEST (GraspEnvelopePipeline, RealPCDSequenceRunsEndToEnd)
{
  PCL_GE_REQUIRE_DATA (kGrabberSequence);
  auto source = pcl::SequenceFrameSource::pcdDirectory (pcl_ge_test::dataPath (kGrabberSequence));
  pcl::GraspEnvelopePipeline pipeline;
  pcl::GraspEnvelopePipelineParameters p;
  p.cache_directory = (fs::path (PCL_GE_BINARY_DIR) / "cache").string ();
  pipeline.setParameters (p);
  pcl::GraspEnvelopePipelineResult r;
  ASSERT_TRUE (pipeline.compute (*source, r)) << pipeline.getLastError ();
  EXPECT_EQ (r.num_frames, 3u);
  EXPECT_FALSE (r.labelled);
  EXPECT_FALSE (r.has_poses);
  // Without poses the camera is tracked against the map; the hand-held camera barely moves.
  EXPECT_TRUE (r.tracked);
  EXPECT_TRUE (r.lost_frames.empty ());
  ASSERT_EQ (r.camera_poses.size (), 3u);
  EXPECT_LT (r.camera_poses.back ().translation ().norm (), 0.05f);
  EXPECT_FALSE (r.objects.empty ());
  EXPECT_NE (r.target_id, 0u);
  // Without poses the up vector comes from the floor: roughly the camera's −y.
  EXPECT_LT (r.up.y (), -0.5f) << r.up.transpose ();
  ASSERT_TRUE (r.mesh);
  EXPECT_GT (r.mesh->polygons.size (), 1000u);
}

TEST (GraspEnvelopePipeline, TracksAHandheldSimulatorSequenceAgainstTheSemanticMap)
{
  pcl::SimulatorFrameSource source;
  source.getSimulator ().setCameraMode (pcl::SimulatedCameraMode::HANDHELD);
  source.getSimulator ().setNumFrames (10);
  pcl::GraspEnvelopePipeline pipeline;
  pcl::GraspEnvelopePipelineParameters p;
  p.cache_directory = (fs::path (PCL_GE_BINARY_DIR) / "cache").string ();
  p.track_with_poses = true; // the first pose places the map, the others are tracked
  pipeline.setParameters (p);
  pcl::GraspEnvelopePipelineResult r;
  ASSERT_TRUE (pipeline.compute (source, r)) << pipeline.getLastError ();
  EXPECT_TRUE (r.labelled);
  EXPECT_TRUE (r.tracked);
  EXPECT_TRUE (r.lost_frames.empty ());
  ASSERT_EQ (r.camera_poses.size (), 10u);
  ASSERT_EQ (r.camera_timestamps.size (), 10u);
  float worst = 0.f;
  for (std::size_t i = 0; i < 10; ++i)
    worst = std::max (
      worst, (r.camera_poses[i].translation () - source.getScene ()->frames[i].camera_to_map.translation ())
               .norm ());
  std::cout << "hand-held simulator, 10 tracked frames: largest position error " << worst * 1000 << " mm\n";
  // Measured 3.3 mm at worst; 1 cm leaves room for the noise model.
  EXPECT_LT (worst, 0.01f);
  EXPECT_FALSE (r.envelopes.empty ());
}

TEST (GraspEnvelopePipeline, TargetLabelOnUnlabelledSourceIsAnError)
{
  PCL_GE_REQUIRE_DATA (kGrabberSequence);
  auto source = pcl::SequenceFrameSource::pcdDirectory (pcl_ge_test::dataPath (kGrabberSequence));
  pcl::GraspEnvelopePipeline pipeline;
  pcl::GraspEnvelopePipelineParameters p;
  p.target_selection = pcl::TargetSelection::LABEL;
  p.target_label = 1;
  pipeline.setParameters (p);
  pcl::GraspEnvelopePipelineResult r;
  EXPECT_FALSE (pipeline.compute (*source, r));
  EXPECT_NE (pipeline.getLastError ().find ("needs a source with instance labels"), std::string::npos)
    << pipeline.getLastError ();
  EXPECT_EQ (pipeline.getFailedStep (), pcl::GraspEnvelopePipeline::Step::CHOOSE_TARGET);
  EXPECT_EQ (pipeline.getLastError ().find ("--"), std::string::npos) << pipeline.getLastError ();
}

TEST (GraspEnvelopePipeline, TargetLabelWithLabelsIgnoredIsAnError)
{
  // The simulator's frames are labelled, but the run is told to ignore labels: one TSDF and
  // clusters, whose numbers are no labels.
  pcl::SimulatorFrameSource source;
  pcl::GraspEnvelopePipeline pipeline;
  pcl::GraspEnvelopePipelineParameters p;
  p.use_instance_labels = false;
  p.target_selection = pcl::TargetSelection::LABEL;
  p.target_label = 1;
  pipeline.setParameters (p);
  pcl::GraspEnvelopePipelineResult r;
  EXPECT_FALSE (pipeline.compute (source, r));
  EXPECT_FALSE (r.labelled);
  EXPECT_FALSE (r.objects.empty ());
  EXPECT_NE (pipeline.getLastError ().find ("needs a source with instance labels"), std::string::npos)
    << pipeline.getLastError ();
  EXPECT_NE (pipeline.getLastError ().find ("ignored"), std::string::npos) << pipeline.getLastError ();
  EXPECT_EQ (pipeline.getFailedStep (), pcl::GraspEnvelopePipeline::Step::CHOOSE_TARGET);
}

TEST (GraspEnvelopePipeline, InvalidParametersFailBeforeTheSourceIsOpened)
{
  pcl::SimulatorFrameSource source;
  pcl::GraspEnvelopePipeline pipeline;
  pcl::GraspEnvelopePipelineParameters p;
  p.resolution = 0.f;
  pipeline.setParameters (p);
  pcl::GraspEnvelopePipelineResult r;
  EXPECT_FALSE (pipeline.compute (source, r));
  EXPECT_EQ (pipeline.getFailedStep (), pcl::GraspEnvelopePipeline::Step::CHECK_PARAMETERS);
  EXPECT_NE (pipeline.getLastError ().find ("resolution"), std::string::npos) << pipeline.getLastError ();
  EXPECT_TRUE (r.stages.empty ());
  p.resolution = 0.01f;
  p.max_envelopes = 0;
  pipeline.setParameters (p);
  EXPECT_FALSE (pipeline.compute (source, r));
  EXPECT_EQ (pipeline.getFailedStep (), pcl::GraspEnvelopePipeline::Step::CHECK_PARAMETERS);
  EXPECT_NE (pipeline.getLastError ().find ("at least 1"), std::string::npos) << pipeline.getLastError ();
  // The contact inset: the estimation's default; negative, NaN and insets reaching half the
  // thinnest finger dimension (Velvet Fingers: 25 mm thick) are refused before anything runs.
  p.max_envelopes = 5;
  EXPECT_EQ (p.contact_inset, pcl::GraspEnvelopeEstimation<pcl::PointXYZ>::kDefaultContactInset);
  for (const float bad : {-0.001f, std::numeric_limits<float>::quiet_NaN (), 0.0125f})
  {
    p.contact_inset = bad;
    pipeline.setParameters (p);
    EXPECT_FALSE (pipeline.compute (source, r)) << bad;
    EXPECT_EQ (pipeline.getFailedStep (), pcl::GraspEnvelopePipeline::Step::CHECK_PARAMETERS) << bad;
    EXPECT_NE (pipeline.getLastError ().find ("contact inset"), std::string::npos)
      << pipeline.getLastError ();
  }
}

TEST (GraspEnvelopePipeline, ViewingAxesChooseTheObjectLookedAt)
{
  std::vector<pcl::PipelineObject> objects (3);
  objects[0].centroid = Eigen::Vector3f (0.3f, 1.f, 0.f);
  objects[1].centroid = Eigen::Vector3f (0.02f, 1.f, 0.f);
  objects[2].centroid = Eigen::Vector3f (0.f, -1.f, 0.f); // behind the camera
  Eigen::Isometry3f cam = pcl::lookAtCameraPose (Eigen::Vector3f::Zero (), Eigen::Vector3f (0.f, 1.f, 0.f));
  EXPECT_EQ (pcl::objectNearestViewingAxes (objects, {cam}), 1);
  EXPECT_EQ (pcl::objectNearestViewingAxes ({}, {cam}), -1);
}
