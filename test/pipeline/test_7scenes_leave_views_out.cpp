// Leave views out on real data (7-Scenes RedKitchen, the table with mugs): envelopes of each mug
// built from a few of the 334 frames through the pipeline's unlabelled path, then every listed
// posture checked against the depth points of all 334 frames — what the left-out frames measured
// is ground truth the envelope never saw. The check is the sequence oracle
// (support/sequence_oracle.h: PCL's ICP to undo the sequence's pose drift near the mug, a
// visibility consensus against depth-edge artefacts, point-in-box tests of the documented
// gripper solids over the whole opening range), which shares no code with the collision pass.
#include <pcl_grasp_envelope/io/depth_image.h>
#include <pcl_grasp_envelope/io/frame_source.h>
#include <pcl_grasp_envelope/io/pose_io.h>
#include <pcl_grasp_envelope/pipeline/grasp_envelope_pipeline.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "support/gripper_oracle.h"
#include "support/sequence_oracle.h"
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

// The two mugs on the table and the frames each envelope is built from (file numbers: frame
// 3·n). The white mug: 5 frames 000000-000036 (stride 9); the flowered mug, seen closest in
// frames 282-318: 7 frames (stride 6).
struct Mug
{
  const char* name;
  Eigen::Vector3f near; // a point picked on it (world frame)
  std::vector<std::size_t> files;
};
const Mug kWhite{"white mug", Eigen::Vector3f (-0.711f, -0.137f, 1.953f), {0, 3, 6, 9, 12}};
const Mug kFlowered{"flowered mug", Eigen::Vector3f (0.27f, -0.06f, 1.83f), {94, 96, 98, 100, 102, 104, 106}};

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

struct PipelineRun
{
  bool ok = false;
  std::string error;
  pcl::GraspEnvelopePipelineResult result;
};

// One pipeline run on a mug's frames, conservative (default) or optimistic unknown-space rule.
PipelineRun
runPipeline (const Mug& mug, bool unknown_free)
{
  PipelineRun run;
  SelectedFrames source (mug.files);
  pcl::GraspEnvelopePipelineParameters p;
  p.use_instance_labels = false;
  p.up = -kGravity.normalized ();
  p.target_selection = pcl::TargetSelection::NEAR_POINT;
  p.target_point = mug.near;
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

// Every frame of the sequence, those of `used` flagged.
bool
loadSequence (const std::vector<std::size_t>& used, std::vector<pcl_ge_test::OracleFrame>& frames,
              std::string& error)
{
  for (std::size_t f = 0; f < kFiles; ++f)
  {
    pcl::RawDepthImage depth;
    pcl_ge_test::OracleFrame o;
    if (!pcl::readDepthPNG (framePath (f, "depth.png"), depth, &error)
        || !pcl::readPoseMatrixFile (framePath (f, "pose.txt"), o.pose, &error))
      return false;
    o.id = static_cast<int> (3 * f);
    o.width = depth.width;
    o.height = depth.height;
    o.depth = std::move (depth.data);
    o.fx = kFx;
    o.fy = kFy;
    o.cx = kCx;
    o.cy = kCy;
    o.used = std::find (used.begin (), used.end (), f) != used.end ();
    frames.push_back (std::move (o));
  }
  return true;
}

// What the oracle finds for every listed posture of a run.
struct Check
{
  std::size_t envelopes = 0, postures = 0, frames_accepted = 0;
  std::size_t colliding = 0;     // a surface point of some frame in the palm or a finger
  std::size_t colliding_raw = 0; // ... counting the artefacts too
  std::size_t no_contact = 0;    // closing from q_max meets no target surface point first
  float largest_shift = 0.f;     // ICP's largest correction of a frame at the mug
  std::vector<int> rejected;
  std::vector<std::string> examples; // the first postures the oracle rejects, and why
};

Check
checkPostures (const Mug& mug, const PipelineRun& run, std::string& error)
{
  Check c;
  std::vector<pcl_ge_test::OracleFrame> frames;
  if (!loadSequence (mug.files, frames, error))
    return c;
  const auto& r = run.result;
  pcl_ge_test::SequenceOracle oracle (std::move (frames));
  // Frames registered on the points within 25 cm of the mug; fitness: 1 cm RMS.
  c.frames_accepted = oracle.prepare (r.target.center (), 0.25f, 1e-4f, 2);
  c.rejected = oracle.rejectedFrames ();
  c.largest_shift = oracle.largestShift ();
  const pcl_ge_test::OracleGripper g
    = pcl_ge_test::OracleGripper::fromJsonText (pcl::GripperModel::velvetFingers ().toJson ());
  // The target, the whole mug: points within 5 cm of the fitted cylinder's side, from 2.5 cm
  // above its bottom (the table lies within a few millimetres of it) to 2 cm above its top.
  // After the re-registration the bodies' surfaces lie within 3 cm of the fitted sides and the
  // handles reach 8-8.5 cm from the axes (measured: the first points closing fingers meet lie at
  // 6.3-8.2 cm from the flowered mug's axis, fitted r 3.6 cm, the outer ones all at the handle's
  // azimuth). Nothing else stands within that band above the table. Collisions count every
  // point, the mug's included; this region only decides what a closing finger may meet first.
  const Eigen::Isometry3f to_primitive = r.target.pose.inverse ();
  const auto is_target = [&] (const Eigen::Vector3f& p)
  {
    const Eigen::Vector3f l = to_primitive * p;
    return l.head<2> ().norm () <= r.target.radius + 0.05f && l.z () >= -0.5f * r.target.height + 0.025f
           && l.z () <= 0.5f * r.target.height + 0.02f;
  };
  c.envelopes = r.envelopes.size ();
  for (const auto& e : r.envelopes)
    for (const auto& m : e.samples)
    {
      ++c.postures;
      const pcl_ge_test::SequenceVerdict v = oracle.check (g, m.pose, e.q_min, e.q_max, is_target);
      c.colliding += v.hits > 0;
      c.colliding_raw += v.raw_hits > 0;
      c.no_contact += !v.contact;
      const Eigen::Vector3f l = to_primitive * (v.hits > 0 ? v.first_hit : v.met);
      if ((v.hits > 0 || !v.contact) && c.examples.size () < 8)
        c.examples.push_back (
          std::string (v.hits > 0 ? (v.first_in_palm ? "palm holds" : "finger holds") : "closing meets first")
          + " a point of frame " + std::to_string (v.hits > 0 ? v.first_frame : v.met_frame) + " at r "
          + std::to_string (l.head<2> ().norm ()) + " az " + std::to_string (std::atan2 (l.y (), l.x ()))
          + " z " + std::to_string (l.z ()) + " (q " + std::to_string (e.q_min) + "-"
          + std::to_string (e.q_max) + ")");
    }
  return c;
}

void
report (const Mug& mug, const PipelineRun& run, const Check& c)
{
  std::printf (
    "%s from %zu frames: %zu envelopes, %zu postures; %zu frames accepted by ICP (largest correction "
    "%.1f mm, %zu rejected); %zu postures hold a surface point of some frame (%zu counting depth-edge "
    "artefacts), %zu without contact; %s\n",
    mug.name, mug.files.size (), c.envelopes, c.postures, c.frames_accepted, 1000.f * c.largest_shift,
    c.rejected.size (), c.colliding, c.colliding_raw, c.no_contact, run.result.diagnosis.summary ().c_str ());
  const auto& st = run.result.depth_view_statistics;
  std::printf (
    "  depth views: %zu points near the mug, %zu seen through by other views; target bound %.1f mm\n",
    st.points, st.discounted, 1000.f * st.target_bound);
  for (const auto& e : c.examples)
    std::printf ("  rejected posture: %s\n", e.c_str ());
}

class SevenScenes : public ::testing::Test
{
protected:
  static void SetUpTestSuite ()
  {
    if (!fs::exists (pcl_ge_test::dataPath (kScene + "/frames/frame-000999.depth.png")))
      return;
    white_ = std::make_unique<PipelineRun> (runPipeline (kWhite, false));
    white_optimistic_ = std::make_unique<PipelineRun> (runPipeline (kWhite, true));
    flowered_ = std::make_unique<PipelineRun> (runPipeline (kFlowered, false));
  }
  static void TearDownTestSuite ()
  {
    white_.reset ();
    white_optimistic_.reset ();
    flowered_.reset ();
  }
  void SetUp () override { PCL_GE_REQUIRE_DATA (kScene + "/frames/frame-000999.depth.png"); }

  static std::unique_ptr<PipelineRun> white_, white_optimistic_, flowered_;
};

std::unique_ptr<PipelineRun> SevenScenes::white_, SevenScenes::white_optimistic_, SevenScenes::flowered_;

} // namespace

TEST_F (SevenScenes, TargetIsTheMug)
{
  for (const auto* run : {white_.get (), flowered_.get ()})
  {
    ASSERT_TRUE (run->ok) << run->error;
    const auto& r = run->result;
    EXPECT_FALSE (r.labelled);
    // A mug: a standing cylinder of mug size at the mug's place (measured: white r 0.045,
    // h 0.073; flowered r 0.036, h 0.078; bounds: r 3-6 cm, h 6-12 cm, within 3 cm of the
    // picked point, axis within 5° of up).
    const Eigen::Vector3f near = run == white_.get () ? kWhite.near : kFlowered.near;
    EXPECT_EQ (r.target.shape, pcl::PrimitiveShape::CYLINDER);
    EXPECT_GT (r.target.radius, 0.03f);
    EXPECT_LT (r.target.radius, 0.06f);
    EXPECT_GT (r.target.height, 0.06f);
    EXPECT_LT (r.target.height, 0.12f);
    EXPECT_LT ((r.target.center () - near).norm (), 0.03f);
    EXPECT_GT (std::abs (r.target.axis ().dot (-kGravity.normalized ())), std::cos (5.f * M_PI / 180.f));
  }
}

TEST_F (SevenScenes, WhiteMugEnvelopesHoldAgainstTheWholeSequence)
{
  ASSERT_TRUE (white_->ok) << white_->error;
  EXPECT_EQ (white_->result.num_frames, kWhite.files.size ());
  ASSERT_FALSE (white_->result.envelopes.empty ()) << "no envelope from 5 frames: " << white_->result.reason;
  std::string error;
  const Check c = checkPostures (kWhite, *white_, error);
  ASSERT_TRUE (error.empty ()) << error;
  report (kWhite, *white_, c);
  // Most of the sequence sees the table near the mug; ICP must place them (measured 162 of 334).
  EXPECT_GT (c.frames_accepted, 120u);
  EXPECT_GT (c.postures, 0u);
  EXPECT_EQ (c.colliding, 0u);
  EXPECT_EQ (c.no_contact, 0u);
}

TEST_F (SevenScenes, FloweredMugEnvelopesHoldAgainstTheWholeSequence)
{
  ASSERT_TRUE (flowered_->ok) << flowered_->error;
  ASSERT_FALSE (flowered_->result.envelopes.empty ())
    << "no envelope from 7 frames: " << flowered_->result.reason;
  std::string error;
  const Check c = checkPostures (kFlowered, *flowered_, error);
  ASSERT_TRUE (error.empty ()) << error;
  report (kFlowered, *flowered_, c);
  EXPECT_GT (c.frames_accepted, 120u);
  EXPECT_GT (c.postures, 0u);
  EXPECT_EQ (c.colliding, 0u);
  EXPECT_EQ (c.no_contact, 0u);
}

TEST_F (SevenScenes, DiagnosisExplainsTheSamples)
{
  ASSERT_TRUE (white_->ok) << white_->error;
  ASSERT_TRUE (white_optimistic_->ok) << white_optimistic_->error;
  for (const auto* run : {white_.get (), white_optimistic_.get (), flowered_.get ()})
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
    ASSERT_EQ (r.sample_states.size (), r.primitive.size ());
    std::size_t valid = 0;
    for (const auto& s : r.sample_states)
      valid += s.valid ();
    EXPECT_EQ (valid, d.valid);
  }
  const auto& dc = white_->result.diagnosis;
  const auto& dopt = white_optimistic_->result.diagnosis;
  EXPECT_TRUE (dc.palm_unknown_occupied && dc.fingers_unknown_occupied);
  EXPECT_FALSE (dopt.palm_unknown_occupied || dopt.fingers_unknown_occupied);
  // The unknown-space rule only moves samples between the later rules: occupied palm cells do
  // not depend on it, the optimistic rule has no unknown removals, and it keeps at least as
  // many samples.
  EXPECT_EQ (dc.palm_occupied, dopt.palm_occupied);
  EXPECT_EQ (dopt.palm_unknown, 0u);
  EXPECT_EQ (dopt.fingers_blocked_by_unknown, 0u);
  EXPECT_LE (dc.valid, dopt.valid);
}
