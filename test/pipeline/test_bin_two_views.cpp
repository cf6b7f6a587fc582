// A real two-camera picking bin (640 x 480 depth in 0.1 mm, per-camera intrinsics and
// camera-to-world poses, empty-bin frames): the cameras' calibrations disagree by about 8 cm in
// world z, so the views must be aligned before fusion. Checks that ViewAlignment recovers the
// offset, and that the pipeline segments the flashlight (a blue cylinder about 2 cm across
// lying on the bin bottom), fits a cylinder to it and lists only postures that hold no depth
// point of either (aligned) view — judged by the test oracle (support/gripper_oracle.h),
// which shares no code with the library.
#include <pcl_grasp_envelope/io/frame_sequence.h>
#include <pcl_grasp_envelope/io/frame_source.h>
#include <pcl_grasp_envelope/pipeline/grasp_envelope_pipeline.h>
#include <pcl_grasp_envelope/pipeline/view_alignment.h>

#include <pcl/kdtree/kdtree_flann.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "support/gripper_oracle.h"
#include "support/test_data_path.h"

namespace
{

constexpr const char* kBin = "arc2017_bin_two_views";
constexpr float kDepthScale = 10000.f; // 0.1 mm units
// The flashlight's surface, world frame, read off camera 0's back-projected depth.
const Eigen::Vector3f kFlashlight (1.017f, 0.191f, -0.2385f);

bool
readViews (std::vector<pcl::SensorFrame>& frames)
{
  pcl::FrameSequence seq;
  if (!seq.openDepthDirectory (pcl_ge_test::dataPath (kBin), kDepthScale) || seq.size () != 2)
    return false;
  frames.resize (2);
  return seq.readFrame (0, frames[0]) && seq.readFrame (1, frames[1]);
}

/** Finite points of \a frame in the map frame under \a camera_to_map, every \a step-th pixel. */
std::vector<Eigen::Vector3f>
mapPoints (const pcl::SensorFrame& frame, const Eigen::Isometry3f& camera_to_map, std::size_t step = 1)
{
  std::vector<Eigen::Vector3f> out;
  for (std::size_t i = 0; i < frame.cloud->size (); i += step)
  {
    const auto& p = (*frame.cloud)[i];
    if (std::isfinite (p.z))
      out.push_back (camera_to_map * p.getVector3fMap ());
  }
  return out;
}

/** Median distance from the points of \a a to their nearest point of \a b, independent of the
 * library (a plain k-d tree over the raw pixels, every 4th pixel). */
float
medianNearest (const std::vector<Eigen::Vector3f>& a, const std::vector<Eigen::Vector3f>& b)
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& p : b)
    cloud->push_back (pcl::PointXYZ (p.x (), p.y (), p.z ()));
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud (cloud);
  std::vector<float> d;
  pcl::Indices k (1);
  std::vector<float> sq (1);
  for (const auto& p : a)
    if (tree.nearestKSearch (pcl::PointXYZ (p.x (), p.y (), p.z ()), 1, k, sq) == 1)
      d.push_back (std::sqrt (sq[0]));
  std::nth_element (d.begin (), d.begin () + d.size () / 2, d.end ());
  return d[d.size () / 2];
}

// The bin's frames with camera 1 moved by \a shift (map frame), as a miscalibrated rig.
class ShiftedCameraSource : public pcl::FrameSource
{
public:
  explicit ShiftedCameraSource (const Eigen::Vector3f& shift) :
    inner_ (pcl::SequenceFrameSource::depthDirectory (pcl_ge_test::dataPath (kBin), kDepthScale))
  {
    shift_.translation () = shift;
  }
  bool open () override { return inner_->open () || keepError (inner_->getLastError ()); }
  bool next (pcl::SensorFrame& frame) override
  {
    if (!inner_->next (frame))
      return inner_->getLastError ().empty () ? false : keepError (inner_->getLastError ());
    if (frame.camera == 1)
      frame.camera_to_map = shift_ * frame.camera_to_map;
    return true;
  }
  std::size_t size () const override { return inner_->size (); }
  bool hasPoses () const override { return true; }
  std::string describe () const override { return "the bin with camera 1 shifted"; }

private:
  pcl::FrameSource::Ptr inner_;
  Eigen::Isometry3f shift_ = Eigen::Isometry3f::Identity ();
};

pcl::GraspEnvelopePipelineParameters
binParameters (float resolution)
{
  pcl::GraspEnvelopePipelineParameters parameters;
  parameters.target_selection = pcl::TargetSelection::NEAR_POINT;
  parameters.target_point = kFlashlight;
  parameters.align_views = true;
  parameters.resolution = resolution;
  parameters.background_source
    = pcl::SequenceFrameSource::depthDirectory (pcl_ge_test::dataPath (kBin), kDepthScale);
  return parameters;
}

} // namespace

// Measured (point-to-plane ICP on the input frames, 1 cm voxels): the bin's centre moves by
// (-0.091, 0.013, -0.091) m, the rotation is 4.3°; median nearest-neighbour distance of view
// 1's downsampled points to view 0's 52.7 -> 10.7 mm, of the raw pixels (every 4th) 58.0 ->
// 8.3 mm. No pure translation does as well (best on a 2 cm grid: 13.6 mm; -80 mm in z alone:
// 19.8 mm). Other settings (point-to-point, 5 mm voxels, the empty-bin frames) agree on the
// z shift (-82 .. -91 mm) and the rotation (4.3 .. 5.9°) but not on x (-1 .. -10 cm), the
// direction between the two cameras, which mostly see opposite walls.
TEST (BinTwoViews, AlignmentRecoversTheCalibrationOffset)
{
  PCL_GE_REQUIRE_DATA (kBin);
  std::vector<pcl::SensorFrame> frames;
  ASSERT_TRUE (readViews (frames));
  ASSERT_TRUE (frames[0].has_pose && frames[1].has_pose);

  pcl::ViewAlignment alignment;
  alignment.addView (frames[0].cloud, frames[0].camera_to_map);
  alignment.addView (frames[1].cloud, frames[1].camera_to_map);
  pcl::ViewAlignmentResult result;
  ASSERT_TRUE (alignment.compute (result)) << alignment.getLastError ();
  ASSERT_EQ (result.views.size (), 2u);
  EXPECT_TRUE (result.views[0].correction.isApprox (Eigen::Isometry3f::Identity ()));

  const auto& r = result.views[1];
  const Eigen::Vector3f bin (0.9745f, 0.1828f, -0.22f); // bin-position.txt
  const Eigen::Vector3f moved = r.correction * bin - bin;
  const float angle = Eigen::AngleAxisf (r.correction.linear ()).angle ();
  std::printf (
    "bin centre moved by (%.4f %.4f %.4f) m, rotation %.2f deg; median NN %.4f -> %.4f m, %zu pairs "
    "(%.0f %%), RMS %.4f m\n",
    moved.x (), moved.y (), moved.z (), angle * 180.f / static_cast<float> (M_PI), r.median_before,
    r.median_after, r.correspondences, 100.f * r.overlap, r.rms);

  // Independent of the library's residual: raw pixels of both views, every 4th.
  const auto view0 = mapPoints (frames[0], frames[0].camera_to_map, 4);
  const float before = medianNearest (mapPoints (frames[1], frames[1].camera_to_map, 4), view0);
  const float after = medianNearest (mapPoints (frames[1], r.correction * frames[1].camera_to_map, 4), view0);
  std::printf ("raw-pixel median NN view 1 -> view 0: %.4f m given, %.4f m aligned\n", before, after);
  EXPECT_GT (before, 0.045f);         // 58 mm measured
  EXPECT_LT (after, 0.012f);          // 8.3 mm measured
  EXPECT_GT (r.median_before, 0.04f); // 52.7 mm measured
  EXPECT_LT (r.median_after, 0.014f); // 10.7 mm measured
  // View 1 sits about 8 cm too high: the correction lowers the bin by 82 .. 91 mm in every
  // setting tried; its size (x included) 0.13 m measured here, 0.09 .. 0.14 m over the settings.
  EXPECT_LT (moved.z (), -0.07f);
  EXPECT_GT (moved.z (), -0.10f);
  EXPECT_GT (moved.norm (), 0.08f);
  EXPECT_LT (moved.norm (), 0.16f);
  EXPECT_LT (angle, 0.12f); // 4.3° measured (0.075 rad), at most 5.9° over the settings

  // A view that shares nothing with the reference (moved 1 m away) is refused, not applied.
  pcl::ViewAlignment far;
  Eigen::Isometry3f away = Eigen::Isometry3f::Identity ();
  away.translation () = Eigen::Vector3f (0.f, 0.f, 1.f);
  far.addView (frames[0].cloud, frames[0].camera_to_map);
  far.addView (frames[1].cloud, away * frames[1].camera_to_map);
  pcl::ViewAlignmentResult refused;
  EXPECT_FALSE (far.compute (refused));
  EXPECT_NE (far.getLastError ().find ("view 1 cannot be aligned"), std::string::npos) << far.getLastError ();
}

// At the default 1 cm the flashlight is no object: it rises about 24 mm above the bin bottom
// (floor z -0.263 beside it), the support plane takes everything within 1.5 cells (15 mm) of it
// and the fused surface (truncation 4 cm) flattens the rest; the nearest object is 12 cm away.
TEST (BinTwoViews, FlashlightIsInsideTheSupportBandAtOneCentimetre)
{
  PCL_GE_REQUIRE_DATA (kBin);
  pcl::GraspEnvelopePipeline pipeline;
  pipeline.setParameters (binParameters (0.01f));
  pcl::FrameSource::Ptr source
    = pcl::SequenceFrameSource::depthDirectory (pcl_ge_test::dataPath (kBin), kDepthScale);
  pcl::GraspEnvelopePipelineResult result;
  EXPECT_FALSE (pipeline.compute (*source, result));
  EXPECT_EQ (pipeline.getFailedStep (), pcl::GraspEnvelopePipeline::Step::CHOOSE_TARGET)
    << pipeline.getLastError ();
  EXPECT_TRUE (result.views_aligned);
}

// At 3 mm (plane band 4.5 mm) the flashlight is one segment of its own. Measured: 285 points,
// 2.4 x 8.4 cm, nearest point 1 mm from the given one. Only the top 7 mm of it lie above the
// plane band, a strip too flat to tell a radius by a free circle fit (0.234 m), so the cylinder
// rests on the support plane instead. With a grid fitted to it, no sample survives the
// collision pass yet (the diagnosis below); every posture listed must hold no point of either
// aligned view.
TEST (BinTwoViews, FlashlightIsSegmentedAtThreeMillimetresAndPosturesAreFree)
{
  PCL_GE_REQUIRE_DATA (kBin);
  pcl::GraspEnvelopePipelineParameters parameters = binParameters (0.003f);
  // A 3 cm object: the paper's grid (0.1-0.3 m from the axis) would put nearly every sample
  // out of the fingers' reach.
  parameters.fit_sample_grid = true;
  pcl::GraspEnvelopePipeline pipeline;
  pipeline.setParameters (parameters);
  pcl::FrameSource::Ptr source
    = pcl::SequenceFrameSource::depthDirectory (pcl_ge_test::dataPath (kBin), kDepthScale);
  pcl::GraspEnvelopePipelineResult result;
  ASSERT_TRUE (pipeline.compute (*source, result)) << pipeline.getLastError ();
  ASSERT_TRUE (result.views_aligned);
  ASSERT_EQ (result.view_alignment.views.size (), 2u);

  // The target is the flashlight itself: near the given point, its size, not merged with the
  // whisk handle (0.911, 0.287) or the scissors (1.095, 0.210).
  const pcl::PipelineObject* target = result.object (result.target_id);
  ASSERT_NE (target, nullptr);
  float nearest = 1e9f;
  for (const auto& p : *target->surface)
    nearest = std::min (nearest, (p.getVector3fMap () - kFlashlight).norm ());
  const Eigen::Vector3f size = target->bounds.sizes ();
  std::printf ("target %u: %zu points, %.3f x %.3f x %.3f m, nearest %.4f m\n", target->id,
               target->surface->size (), size.x (), size.y (), size.z (), nearest);
  EXPECT_LT (nearest, 0.01f);
  EXPECT_LT (std::min (size.x (), size.y ()), 0.035f); // 2.4 cm measured
  EXPECT_GT (std::max (size.x (), size.y ()), 0.06f);  // 8.4 cm measured (flashlight ~9 cm)
  EXPECT_LT (std::max (size.x (), size.y ()), 0.11f);
  EXPECT_LT (size.z (), 0.03f);
  EXPECT_FALSE (target->bounds.contains (Eigen::Vector3f (0.911f, 0.287f, -0.244f)));
  EXPECT_FALSE (target->bounds.contains (Eigen::Vector3f (1.095f, 0.210f, -0.246f)));

  // The cylinder lies along the flashlight (horizontal axis, its length) and rests on the bin
  // floor: the free circle fit gives 0.234 m (see above), the fit resting on the support plane
  // half the flashlight's height above it (measured r 0.0148 m, centre z -0.248, floor -0.263;
  // the flashlight is about 2.4 cm across: bounds 1-2 cm, centre 5-25 mm above the floor).
  const Eigen::Vector3f c = result.target.center ();
  const Eigen::Vector3f axis = result.target.pose.linear ().col (2);
  std::printf (
    "cylinder r %.4f h %.4f at (%.3f %.3f %.3f), axis (%.2f %.2f %.2f); %zu envelopes, %zu valid; %s\n",
    result.target.radius, result.target.height, c.x (), c.y (), c.z (), axis.x (), axis.y (), axis.z (),
    result.envelopes.size (), result.valid_samples, result.diagnosis.summary ().c_str ());
  ASSERT_EQ (result.target.shape, pcl::PrimitiveShape::CYLINDER);
  EXPECT_LT (std::abs (axis.z ()), 0.2f);
  EXPECT_GT (result.target.height, 0.06f);
  EXPECT_LT (result.target.height, 0.11f);
  EXPECT_GT (result.target.radius, 0.01f);
  EXPECT_LT (result.target.radius, 0.02f);
  EXPECT_GT (c.z (), -0.263f + 0.005f);
  EXPECT_LT (c.z (), -0.263f + 0.025f);
  // The fitted grid: from 5 mm off the surface to the fingers' reach, heights within the
  // cylinder.
  EXPECT_NEAR (result.primitive.getAxis (0).min, result.target.radius + 0.005f, 0.0051f);
  EXPECT_LE (result.primitive.getAxis (2).max, 0.5f * result.target.height + 0.0051f);

  ASSERT_TRUE (result.diagnosis.available);
  if (result.envelopes.empty ())
  {
    EXPECT_FALSE (result.reason.empty ());
    // The blocking rule is named. Measured: 1440 samples without contact, 6227 with the palm
    // in occupied and 2374 in unknown cells, 459 with fingers blocked (the floor 15 mm below
    // the axis, the neighbours 8-12 cm away): the palm removes most.
    EXPECT_GT (result.diagnosis.palm_occupied + result.diagnosis.palm_unknown, result.diagnosis.samples / 2);
  }

  // Every listed posture, at its mid opening, holds no depth point of either aligned view.
  std::vector<pcl::SensorFrame> frames;
  ASSERT_TRUE (readViews (frames));
  std::vector<Eigen::Vector3f> points;
  for (int v = 0; v < 2; ++v)
  {
    const auto p = mapPoints (frames[v], result.view_alignment.views[v].correction * frames[v].camera_to_map);
    points.insert (points.end (), p.begin (), p.end ());
  }
  const pcl_ge_test::OracleGripper g
    = pcl_ge_test::OracleGripper::fromJsonText (parameters.gripper.toJson ());
  std::size_t checked = 0, palm_hits = 0, finger_hits = 0;
  for (const auto& e : result.envelopes)
    for (const auto& m : e.samples)
    {
      const Eigen::Isometry3f to_gripper = m.pose.inverse ();
      const float q = 0.5f * (e.q_min + e.q_max);
      ++checked;
      for (const auto& p : points)
      {
        const Eigen::Vector3f l = to_gripper * p;
        palm_hits += pcl_ge_test::palmHolds (g, l) ? 1 : 0;
        finger_hits += pcl_ge_test::fingersHold (g, q, l) ? 1 : 0;
      }
    }
  std::printf ("postures checked %zu: palm hits %zu, finger hits %zu\n", checked, palm_hits, finger_hits);
  EXPECT_EQ (palm_hits, 0u);
  EXPECT_EQ (finger_hits, 0u);
}

// A rig whose camera 1 is 0.5 m off shares nothing within reach of the ICP rounds: the run
// fails in the alignment step, naming the view and the figures, rather than fusing it.
TEST (BinTwoViews, PipelineRefusesAnAlignmentThatFails)
{
  PCL_GE_REQUIRE_DATA (kBin);
  pcl::GraspEnvelopePipelineParameters parameters = binParameters (0.01f);
  parameters.background_source.reset ();
  pcl::GraspEnvelopePipeline pipeline;
  pipeline.setParameters (parameters);
  ShiftedCameraSource source (Eigen::Vector3f (0.f, 0.f, 0.5f));
  pcl::GraspEnvelopePipelineResult result;
  EXPECT_FALSE (pipeline.compute (source, result));
  EXPECT_EQ (pipeline.getFailedStep (), pcl::GraspEnvelopePipeline::Step::ALIGN_VIEWS);
  EXPECT_NE (pipeline.getLastError ().find ("view 1 cannot be aligned"), std::string::npos)
    << pipeline.getLastError ();
  EXPECT_FALSE (result.views_aligned);
}
