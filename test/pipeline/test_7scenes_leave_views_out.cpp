// Leave views out on real data (7-Scenes RedKitchen, the table with mugs): envelopes of a mug
// built from 5 of the 334 frames through the pipeline's unlabelled path, then every listed
// posture checked against the depth points of all 334 frames — what the 329 left-out frames
// measured is ground truth the envelope never saw. The check is the test oracle
// (support/gripper_oracle.h), which shares no code with the collision pass; the points are
// back-projected here from the depth PNGs with the dataset's intrinsics and poses.
#include <pcl_grasp_envelope/envelope/grasp_envelope_estimation.h>
#include <pcl_grasp_envelope/envelope/point_cloud_occupancy_source.h>
#include <pcl_grasp_envelope/io/depth_image.h>
#include <pcl_grasp_envelope/io/frame_source.h>
#include <pcl_grasp_envelope/io/pose_io.h>
#include <pcl_grasp_envelope/pipeline/collision_map_cache.h>
#include <pcl_grasp_envelope/pipeline/grasp_envelope_pipeline.h>
#include <pcl_grasp_envelope/pipeline/unlabelled_scene_model.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "support/gripper_oracle.h"
#include "support/test_data_path.h"

namespace fs = std::filesystem;

namespace
{

const std::string kScene = "7scenes_redkitchen";
constexpr std::size_t kFiles = 334; // frames 000000, 000003, ..., 000999
// The dataset's depth camera (camera-intrinsics.txt) and gravity (gravity-direction.txt).
constexpr float kFx = 585.f, kFy = 585.f, kCx = 320.f, kCy = 240.f;
const Eigen::Vector3f kGravity (-8.874603550000000410e-03f, 9.044256210000000129e-01f,
                                4.265391829999999884e-01f);
// The envelope's frames: 5 kept frames, stride 3 (frames 000000, 000009, ..., 000036).
const std::vector<std::size_t> kUsed = {0, 3, 6, 9, 12};
// The mug on the table: centre of the cylinder pcl_ge_pipeline --up (minus gravity) fits on
// these frames (measured: r 0.045, h 0.073 at (-0.711, -0.146, 1.956); earlier builds of the
// segmentation fitted r 0.040, h 0.085).
const Eigen::Vector3f kMug (-0.711f, -0.137f, 1.953f);
constexpr float kRegion = 0.4f; // points kept within this of the target centre, m
constexpr int kPixelStep = 2;   // every 2nd pixel in u and v (about 7 mm apart at 2 m)

std::string
framePath (std::size_t file, const char* suffix)
{
  char name[64];
  std::snprintf (name, sizeof (name), "frame-%06zu.%s", 3 * file, suffix);
  return pcl_ge_test::dataPath (kScene + "/frames/" + name);
}

// The frames `files` of the sequence, in that order (per-frame pose matrices, the given K).
class SelectedFrames : public pcl::FrameSource
{
public:
  explicit SelectedFrames (std::vector<std::size_t> files) : files_ (std::move (files)) {}
  bool open () override
  {
    given_ = 0;
    return seq_.openDepthDirectory (pcl_ge_test::dataPath (kScene + "/frames"),
                                    pcl::CameraIntrinsics (kFx, kFy, kCx, kCy, 640, 480), 1000.f)
           || keepError (seq_.getLastError ());
  }
  bool next (pcl::SensorFrame& frame) override
  {
    if (given_ >= files_.size ())
      return false;
    if (!seq_.readFrame (files_[given_], frame))
      return keepError (seq_.getLastError ());
    ++given_;
    return true;
  }
  std::size_t size () const override { return files_.size (); }
  bool hasPoses () const override { return true; }
  std::string describe () const override { return std::to_string (files_.size ()) + " 7-Scenes frames"; }

private:
  std::vector<std::size_t> files_;
  pcl::FrameSequence seq_;
  std::size_t given_ = 0;
};

// Points of all frames near the target, with the frame each came from, in a hash grid.
struct ScenePoints
{
  std::vector<Eigen::Vector3f> points;
  std::vector<bool> left_out; // from a frame the envelope did not use
  std::size_t frames = 0, measured = 0;
  double load_ms = 0.0;
  float cell = 0.05f;
  std::unordered_map<std::int64_t, std::vector<std::uint32_t>> grid;

  std::int64_t key (int i, int j, int k) const
  {
    return (static_cast<std::int64_t> (i + (1 << 20)) << 42)
           | (static_cast<std::int64_t> (j + (1 << 20)) << 21) | static_cast<std::int64_t> (k + (1 << 20));
  }
  void index ()
  {
    for (std::uint32_t n = 0; n < points.size (); ++n)
    {
      const Eigen::Vector3f c = points[n] / cell;
      grid[key (int (std::floor (c.x ())), int (std::floor (c.y ())), int (std::floor (c.z ())))].push_back (
        n);
    }
  }
  // Indices of the points within `radius` of `p`.
  void near (const Eigen::Vector3f& p, float radius, std::vector<std::uint32_t>& out) const
  {
    out.clear ();
    const Eigen::Vector3f lo = (p.array () - radius) / cell, hi = (p.array () + radius) / cell;
    for (int i = int (std::floor (lo.x ())); i <= int (std::floor (hi.x ())); ++i)
      for (int j = int (std::floor (lo.y ())); j <= int (std::floor (hi.y ())); ++j)
        for (int k = int (std::floor (lo.z ())); k <= int (std::floor (hi.z ())); ++k)
        {
          const auto it = grid.find (key (i, j, k));
          if (it == grid.end ())
            continue;
          for (const std::uint32_t n : it->second)
            if ((points[n] - p).squaredNorm () <= radius * radius)
              out.push_back (n);
        }
  }
};

bool
loadAllFrames (const Eigen::Vector3f& centre, ScenePoints& s, std::string& error)
{
  const auto t0 = std::chrono::steady_clock::now ();
  std::vector<bool> used (kFiles, false);
  for (const std::size_t f : kUsed)
    used[f] = true;
  for (std::size_t f = 0; f < kFiles; ++f)
  {
    pcl::RawDepthImage depth;
    Eigen::Isometry3f pose;
    if (!pcl::readDepthPNG (framePath (f, "depth.png"), depth, &error)
        || !pcl::readPoseMatrixFile (framePath (f, "pose.txt"), pose, &error))
      return false;
    ++s.frames;
    for (int v = 0; v < depth.height; v += kPixelStep)
      for (int u = 0; u < depth.width; u += kPixelStep)
      {
        const std::uint16_t raw = depth.at (u, v);
        if (raw == 0 || raw == 65535) // no measurement (SOURCE.md)
          continue;
        ++s.measured;
        const float z = 1e-3f * raw;
        const Eigen::Vector3f p = pose * Eigen::Vector3f ((u - kCx) * z / kFx, (v - kCy) * z / kFy, z);
        if ((p - centre).squaredNorm () < kRegion * kRegion)
        {
          s.points.push_back (p);
          s.left_out.push_back (!used[f]);
        }
      }
  }
  s.index ();
  s.load_ms = std::chrono::duration<double, std::milli> (std::chrono::steady_clock::now () - t0).count ();
  return true;
}

// One pipeline run on the 5 frames, conservative (default) or optimistic unknown-space rule.
struct PipelineRun
{
  bool ok = false;
  std::string error;
  pcl::GraspEnvelopePipelineResult result;
};

PipelineRun
runPipeline (bool unknown_free)
{
  PipelineRun run;
  SelectedFrames source (kUsed);
  pcl::GraspEnvelopePipelineParameters p;
  p.use_instance_labels = false;
  p.up = -kGravity.normalized ();
  p.target_selection = pcl::TargetSelection::NEAR_POINT;
  p.target_point = kMug;
  p.propose_next_view = false;
  if (unknown_free)
    p.palm_unknown_occupied = p.fingers_unknown_occupied = false;
  p.cache_directory = (fs::path (PCL_GE_BINARY_DIR) / "cache").string ();
  pcl::GraspEnvelopePipeline pipeline;
  pipeline.setParameters (p);
  run.ok = pipeline.compute (source, run.result);
  run.error = pipeline.getLastError ();
  return run;
}

// The conservative run's collision pass again, step by step as the pipeline runs it (same
// volume settings, up vector, target, collision map and target shape), for its per-sample
// states; `diagnosis` receives its counts, which must equal the pipeline's.
bool
conservativeSampleStates (const pcl::GraspEnvelopePipelineResult& r,
                          std::vector<pcl::GraspSampleState>& states, pcl::GraspEnvelopeDiagnosis& diagnosis,
                          std::string& error)
{
  pcl::SparseTSDFVolumeParameters volume;
  const pcl::GraspEnvelopePipelineParameters defaults;
  volume.voxel_size = defaults.resolution;
  volume.truncation_distance = 4.f * defaults.resolution;
  volume.max_depth = defaults.max_depth;
  pcl::UnlabelledSceneModel model (volume);
  SelectedFrames source (kUsed);
  if (!source.open ())
    return error = source.getLastError (), false;
  pcl::SensorFrame frame;
  std::vector<pcl::TargetMarkingOccupancySource::ObservingView> views;
  while (source.next (frame))
  {
    model.integrate (frame.cloud, frame.intrinsics, frame.camera_to_map);
    views.push_back ({frame.camera_to_map, frame.intrinsics});
  }
  model.setUpVector (r.up);
  pcl::SceneObjects found;
  if (!model.findObjects (found))
    return error = model.getLastError (), false;
  const pcl::PipelineObject* target = nullptr;
  for (const auto& o : found.objects)
    if (o.id == r.target_id)
      target = &o;
  pcl::OccupancySource::ConstPtr occupancy;
  if (!target || !model.getOccupancySource (*target, occupancy))
    return error = "target " + std::to_string (r.target_id) + " not found again", false;
  auto marking = std::make_shared<pcl::TargetMarkingOccupancySource> (occupancy);
  marking->setTargetSolid (r.target.shape, r.target.pose, r.target.radius, r.target.height,
                           0.5f * defaults.resolution, r.up, defaults.resolution);
  marking->setObservingViews (views);
  occupancy = marking;
  pcl::CollisionMapCache cache ((fs::path (PCL_GE_BINARY_DIR) / "cache").string ());
  pcl::CollisionMapCache::Entry entry;
  if (!cache.obtain (defaults.gripper, r.primitive, defaults.resolution, entry))
    return error = cache.getLastError (), false;
  pcl::GraspEnvelopeEstimation<pcl::PointXYZ> estimation;
  estimation.setOccupancySource (occupancy);
  estimation.setPrimitive (r.primitive);
  estimation.setCollisionMap (entry.map);
  estimation.setGripper (defaults.gripper);
  estimation.setUnknownPolicy (true, true);
  estimation.setTargetShape (r.target.shape, r.target.pose, r.target.radius, r.target.height);
  if (!estimation.computeSampleStates (states))
    return error = estimation.getLastError (), false;
  diagnosis = estimation.getDiagnosis ();
  return true;
}

// What the oracle finds for every listed posture of a run.
struct Check
{
  std::size_t envelopes = 0, postures = 0, points_checked = 0;
  std::size_t colliding = 0;          // a point of any frame in the palm or in a finger at mid opening
  std::size_t colliding_left_out = 0; // ... a point of a left-out frame
  std::size_t no_contact = 0;         // closing from mid opening meets no target-region point first
};

Check
checkPostures (const PipelineRun& run, const ScenePoints& s)
{
  Check c;
  const auto& r = run.result;
  const pcl_ge_test::OracleGripper g
    = pcl_ge_test::OracleGripper::fromJsonText (pcl::GripperModel::velvetFingers ().toJson ());
  // The target region: points within 2 cm of the fitted cylinder's side, from 2.5 cm above its
  // bottom (the table lies about 6 mm above the fitted bottom, with about 7 mm of noise:
  // measured on these frames) to 2 cm above its top.
  const Eigen::Isometry3f to_primitive = r.target.pose.inverse ();
  std::vector<std::uint8_t> is_target (s.points.size ());
  for (std::size_t n = 0; n < s.points.size (); ++n)
  {
    const Eigen::Vector3f l = to_primitive * s.points[n];
    is_target[n] = l.head<2> ().norm () <= r.target.radius + 0.02f
                   && l.z () >= -0.5f * r.target.height + 0.025f && l.z () <= 0.5f * r.target.height + 0.02f;
  }
  const float reach = g.palm_size.norm () + g.palm_center.norm () + g.finger_base + g.finger_length
                      + g.finger_thickness + g.finger_width + 0.01f;
  std::vector<std::uint32_t> near;
  std::vector<Eigen::Vector3f> pts, left;
  std::vector<std::uint8_t> tgt;
  c.envelopes = r.envelopes.size ();
  for (const auto& e : r.envelopes)
    for (const auto& m : e.samples)
    {
      ++c.postures;
      s.near (m.pose.translation (), reach, near);
      pts.clear ();
      tgt.clear ();
      left.clear ();
      for (const std::uint32_t n : near)
      {
        pts.push_back (s.points[n]);
        tgt.push_back (is_target[n]);
        if (s.left_out[n])
          left.push_back (s.points[n]);
      }
      c.points_checked += pts.size ();
      // Contact tolerance 5 mm: the poses of distant frames disagree by a few millimetres.
      const auto v = pcl_ge_test::checkPosture (g, m.pose, e.q_min, e.q_max, pts, tgt, 0.005f);
      const auto vl = pcl_ge_test::checkPosture (g, m.pose, e.q_min, e.q_max, left, {}, 0.f);
      c.colliding += !v.collisionFree ();
      c.colliding_left_out += !vl.collisionFree ();
      c.no_contact += !v.contact;
    }
  return c;
}

class SevenScenesLeaveViewsOut : public ::testing::Test
{
protected:
  static void SetUpTestSuite ()
  {
    if (!fs::exists (pcl_ge_test::dataPath (kScene + "/frames/frame-000999.depth.png")))
      return;
    conservative_ = std::make_unique<PipelineRun> (runPipeline (false));
    optimistic_ = std::make_unique<PipelineRun> (runPipeline (true));
    if (conservative_->ok
        && !conservativeSampleStates (conservative_->result, states_, states_diagnosis_, states_error_))
      states_.clear ();
    points_ = std::make_unique<ScenePoints> ();
    const Eigen::Vector3f centre = conservative_->ok ? conservative_->result.target.center () : kMug;
    if (!loadAllFrames (centre, *points_, load_error_))
      points_.reset ();
  }
  static void TearDownTestSuite ()
  {
    conservative_.reset ();
    optimistic_.reset ();
    points_.reset ();
  }
  void SetUp () override { PCL_GE_REQUIRE_DATA (kScene + "/frames/frame-000999.depth.png"); }

  static std::unique_ptr<PipelineRun> conservative_, optimistic_;
  static std::unique_ptr<ScenePoints> points_;
  static std::string load_error_;
  static std::vector<pcl::GraspSampleState> states_;
  static pcl::GraspEnvelopeDiagnosis states_diagnosis_;
  static std::string states_error_;
};

std::unique_ptr<PipelineRun> SevenScenesLeaveViewsOut::conservative_, SevenScenesLeaveViewsOut::optimistic_;
std::unique_ptr<ScenePoints> SevenScenesLeaveViewsOut::points_;
std::string SevenScenesLeaveViewsOut::load_error_;
std::vector<pcl::GraspSampleState> SevenScenesLeaveViewsOut::states_;
pcl::GraspEnvelopeDiagnosis SevenScenesLeaveViewsOut::states_diagnosis_;
std::string SevenScenesLeaveViewsOut::states_error_;

} // namespace

TEST_F (SevenScenesLeaveViewsOut, TargetIsTheMug)
{
  ASSERT_TRUE (conservative_->ok) << conservative_->error;
  const auto& r = conservative_->result;
  EXPECT_EQ (r.num_frames, kUsed.size ());
  EXPECT_FALSE (r.labelled);
  // A mug: a standing cylinder of mug size at the mug's place (measured r 0.040, h 0.085,
  // axis along up by construction; bounds: r 3-6 cm, h 6-12 cm, within 3 cm, axis within 5°).
  EXPECT_EQ (r.target.shape, pcl::PrimitiveShape::CYLINDER);
  EXPECT_GT (r.target.radius, 0.03f);
  EXPECT_LT (r.target.radius, 0.06f);
  EXPECT_GT (r.target.height, 0.06f);
  EXPECT_LT (r.target.height, 0.12f);
  EXPECT_LT ((r.target.center () - kMug).norm (), 0.03f);
  EXPECT_GT (std::abs (r.target.axis ().dot (-kGravity.normalized ())), std::cos (5.f * M_PI / 180.f));
}

TEST_F (SevenScenesLeaveViewsOut, PosturesHoldAgainstAllFrames)
{
  ASSERT_TRUE (conservative_->ok) << conservative_->error;
  ASSERT_TRUE (optimistic_->ok) << optimistic_->error;
  ASSERT_TRUE (points_) << load_error_;
  EXPECT_EQ (points_->frames, kFiles);
  std::size_t left_out_points = 0;
  for (const bool l : points_->left_out)
    left_out_points += l;
  // Most of what is known near the mug comes from the frames the envelopes never saw.
  EXPECT_GT (left_out_points, points_->points.size () / 2);

  const Check c = checkPostures (*conservative_, *points_);
  const Check o = checkPostures (*optimistic_, *points_);
  std::printf (
    "all %zu frames: %zu measured pixels (every %d pixels in u and v), %zu within %.1f m of the target "
    "(%zu from left-out frames), loaded in %.0f ms\n",
    points_->frames, points_->measured, kPixelStep, points_->points.size (), kRegion, left_out_points,
    points_->load_ms);
  for (const auto* x : {&c, &o})
    std::printf (
      "unknown %s: %zu envelopes, %zu postures, %zu point tests; %zu postures with a point in the palm "
      "or a finger (%zu with a left-out frame's point), %zu without contact; %s\n",
      x == &c ? "occupied" : "free", x->envelopes, x->postures, x->points_checked, x->colliding,
      x->colliding_left_out, x->no_contact,
      (x == &c ? conservative_ : optimistic_)->result.diagnosis.summary ().c_str ());
  // The conservative default: every listed posture is free of every frame's points and closes
  // onto the mug.
  EXPECT_EQ (c.colliding, 0u);
  EXPECT_EQ (c.no_contact, 0u);
  // Measured: no envelope from these 5 frames with either rule, nor from any 5-frame window
  // (frames k, k+9, ..., k+36) at 60-frame steps over the sequence where the mug is found (11
  // windows, the paper's grid and the fitted grid), nor with 5 mm cells, nor with a spherical
  // grid over the mug (top approaches). Why, on these frames:
  // - the frames disagree about where the mug is: its front surface lies 45-50 mm from the
  //   fitted axis in frame 000000 and 40 mm in frame 000036, so the measured points (evidence
  //   cells, kept as obstacles) form a shell about 2 cm thick around the fused surface, and the
  //   rim 1-2 cm above the fitted top is measured but not in the target's segment;
  // - with a 90 mm palm, only the highest rows of side approaches clear the table (the fitted
  //   grid's top row, the paper grid's top two), and there the palm meets that shell or, on the
  //   side away from the cameras and in front of the mug, unknown cells: mostly depth holes
  //   (0-5 of the 9 pixels around each such cell's pixel have a depth, in each of the 5 frames);
  // - from above (spherical grid, inclination 0-0.8 rad), 6159 of 10500 samples have their
  //   fingers blocked by the shell and the rim before they reach a target point.
  // Counting the shell as the target's lets 41 postures of a spherical grid through, all free
  // of the 2.1 million points of all 334 frames, but 31 of them meet no target point when they
  // close: the shell cannot certify contact. The diagnosis test checks the counts; this check
  // is then empty, which the skip makes visible.
  if (c.postures == 0)
    GTEST_SKIP () << "no listed posture to check: " << conservative_->result.reason;
}

TEST_F (SevenScenesLeaveViewsOut, DiagnosisExplainsMissingEnvelopes)
{
  ASSERT_TRUE (conservative_->ok) << conservative_->error;
  ASSERT_TRUE (optimistic_->ok) << optimistic_->error;
  for (const auto* run : {conservative_.get (), optimistic_.get ()})
  {
    const auto& r = run->result;
    const auto& d = r.diagnosis;
    ASSERT_TRUE (d.available);
    EXPECT_EQ (d.samples, r.primitive.size ());
    // Every sample is counted once: under the first rule that removes it, or valid.
    EXPECT_EQ (d.no_target_contact + d.palm_occupied + d.palm_unknown + d.fingers_blocked + d.outside_cone
                 + d.valid,
               d.samples);
    EXPECT_EQ (d.valid, r.valid_samples);
    EXPECT_EQ (r.envelopes.empty (), d.valid == 0);
    if (r.envelopes.size () < 5)
      EXPECT_FALSE (r.reason.empty ());
  }
  const auto& dc = conservative_->result.diagnosis;
  const auto& dopt = optimistic_->result.diagnosis;
  EXPECT_TRUE (dc.palm_unknown_occupied && dc.fingers_unknown_occupied);
  EXPECT_FALSE (dopt.palm_unknown_occupied || dopt.fingers_unknown_occupied);
  // The unknown-space rule only moves samples between the later rules: contact and occupied
  // palm cells do not depend on it, the optimistic rule has no unknown removals, and what the
  // conservative rule removes for unknown cells is valid or finger-blocked under the other.
  EXPECT_EQ (dc.no_target_contact, dopt.no_target_contact);
  EXPECT_EQ (dc.palm_occupied, dopt.palm_occupied);
  EXPECT_EQ (dopt.palm_unknown, 0u);
  EXPECT_EQ (dopt.fingers_blocked_by_unknown, 0u);
  EXPECT_LE (dc.valid, dopt.valid);
  EXPECT_EQ (dc.palm_unknown + dc.fingers_blocked + dc.valid, dopt.fingers_blocked + dopt.valid);
}

TEST_F (SevenScenesLeaveViewsOut, UnknownSpaceRejectionsAgainstLeftOutFrames)
{
  // The samples the conservative rule removes for unknown space alone (the optimistic rule
  // would keep them for that rule): how many of them the left-out frames show blocked.
  ASSERT_TRUE (conservative_->ok) << conservative_->error;
  ASSERT_FALSE (states_.empty ()) << states_error_;
  ASSERT_TRUE (points_) << load_error_;
  const auto& r = conservative_->result;
  // The replayed pass is the pipeline's: the same counts.
  const auto& d = r.diagnosis;
  EXPECT_EQ (states_diagnosis_.no_target_contact, d.no_target_contact);
  EXPECT_EQ (states_diagnosis_.palm_occupied, d.palm_occupied);
  EXPECT_EQ (states_diagnosis_.palm_unknown, d.palm_unknown);
  EXPECT_EQ (states_diagnosis_.fingers_blocked, d.fingers_blocked);
  EXPECT_EQ (states_diagnosis_.valid, d.valid);
  ASSERT_EQ (states_.size (), r.primitive.size ());

  const pcl_ge_test::OracleGripper g
    = pcl_ge_test::OracleGripper::fromJsonText (pcl::GripperModel::velvetFingers ().toJson ());
  const float palm_reach = 0.5f * g.palm_size.norm () + 1e-3f;
  std::vector<std::uint32_t> near;
  std::size_t palm_unknown = 0, palm_seen_blocked = 0, fingers_unknown = 0, fingers_seen_blocked = 0;
  for (std::size_t i = 0; i < states_.size (); ++i)
  {
    const auto& st = states_[i];
    const bool by_palm = st.target_contact && st.palm_unknown;
    const bool by_fingers = st.target_contact && !st.palm_collision && st.fingers_unknown;
    if (!by_palm && !by_fingers)
      continue;
    const Eigen::Isometry3f pose = r.primitive.getPose () * r.primitive.samplePose (i);
    const Eigen::Isometry3f to_gripper = pose.inverse ();
    if (by_palm)
    {
      ++palm_unknown;
      points_->near (pose * g.palm_center, palm_reach, near);
      std::size_t hits = 0;
      for (const std::uint32_t n : near)
        hits += points_->left_out[n] && pcl_ge_test::palmHolds (g, to_gripper * points_->points[n]);
      palm_seen_blocked += hits > 0;
    }
    else
    {
      // Opened to the sample's largest opening: does a left-out frame's point lie in a finger?
      ++fingers_unknown;
      points_->near (pose.translation (), g.finger_base + g.finger_length + g.finger_width, near);
      std::size_t hits = 0;
      for (const std::uint32_t n : near)
        hits
          += points_->left_out[n] && pcl_ge_test::fingersHold (g, st.q_max, to_gripper * points_->points[n]);
      fingers_seen_blocked += hits > 0;
    }
  }
  std::printf (
    "conservative rule: %zu samples removed for unknown cells in the palm, %zu of them with a left-out "
    "frame's point in the palm; %zu for unknown cells under the fingers, %zu with such a point\n",
    palm_unknown, palm_seen_blocked, fingers_unknown, fingers_seen_blocked);
  EXPECT_EQ (palm_unknown, d.palm_unknown);
}
