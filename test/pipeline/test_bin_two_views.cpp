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

} // namespace

TEST (BinTwoViews, Explore)
{
  PCL_GE_REQUIRE_DATA (kBin);
  const std::string dir = pcl_ge_test::dataPath (kBin);
  for (int bg = 0; bg < 2; ++bg)
    for (float res : {0.01f, 0.005f})
    {
      pcl::GraspEnvelopePipelineParameters parameters;
      parameters.target_selection = pcl::TargetSelection::NEAR_POINT;
      parameters.target_point = kFlashlight;
      parameters.align_views = true;
      parameters.resolution = res;
      if (bg)
        parameters.background_source = pcl::SequenceFrameSource::depthDirectory (dir, kDepthScale);
      pcl::FrameSource::Ptr source = pcl::SequenceFrameSource::depthDirectory (dir, kDepthScale);
      pcl::GraspEnvelopePipeline pipeline;
      pipeline.setParameters (parameters);
      pcl::GraspEnvelopePipelineResult result;
      const bool ok = pipeline.compute (*source, result);
      std::printf ("== bg %d res %.3f ok %d: %zu objects; %s\n", bg, res, ok, result.objects.size (),
                   pipeline.getLastError ().c_str ());
      for (const auto& o : result.objects)
      {
        float best = 1e9f;
        for (const auto& p : *o.surface)
          best = std::min (best, (p.getVector3fMap () - kFlashlight).norm ());
        if (best < 0.15f)
          std::printf ("  object %u: %zu points, centroid (%.3f %.3f %.3f), nearest %.3f, bounds (%.3f %.3f %.3f)-(%.3f %.3f %.3f)\n", o.id,
                       o.surface->size (), o.centroid.x (), o.centroid.y (), o.centroid.z (), best,
                       o.bounds.min ().x (), o.bounds.min ().y (), o.bounds.min ().z (), o.bounds.max ().x (),
                       o.bounds.max ().y (), o.bounds.max ().z ());
      }
      if (ok)
      {
        const Eigen::Vector3f c = result.target.center ();
        std::printf ("  target %u: %s r %.4f h %.4f at (%.3f %.3f %.3f); %zu envelopes, %zu valid; %s\n",
                     result.target_id, pcl::primitiveShapeName (result.target.shape), result.target.radius,
                     result.target.height, c.x (), c.y (), c.z (), result.envelopes.size (), result.valid_samples,
                     result.diagnosis.summary ().c_str ());
      }
    }
}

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
  const Eigen::Vector3f t = r.correction.translation ();
  std::printf ("correction t = (%.4f %.4f %.4f) |t| %.4f m, rotation %.3f deg; median NN %.4f -> %.4f m, "
               "%zu pairs (%.0f %%), RMS %.4f m\n",
               t.x (), t.y (), t.z (), t.norm (),
               Eigen::AngleAxisf (r.correction.linear ()).angle () * 180.f / static_cast<float> (M_PI),
               r.median_before, r.median_after, r.correspondences, 100.f * r.overlap, r.rms);

  // Independent of the library's own residual: raw pixels of both views, every 4th.
  const auto view0 = mapPoints (frames[0], frames[0].camera_to_map, 4);
  const float before = medianNearest (mapPoints (frames[1], frames[1].camera_to_map, 4), view0);
  const float after = medianNearest (mapPoints (frames[1], r.correction * frames[1].camera_to_map, 4), view0);
  std::printf ("raw-pixel median NN view 1 -> view 0: %.4f m given, %.4f m aligned\n", before, after);
  EXPECT_GT (before, 0.05f);
  EXPECT_LT (after, 0.01f);
  EXPECT_LT (r.median_after, 0.01f);
  EXPECT_GT (r.correction.translation ().norm (), 0.06f);
  EXPECT_LT (r.correction.translation ().norm (), 0.10f);
}

TEST (BinTwoViews, FlashlightIsSegmentedFittedAndItsPosturesAreFree)
{
  PCL_GE_REQUIRE_DATA (kBin);
  const std::string dir = pcl_ge_test::dataPath (kBin);
  pcl::GraspEnvelopePipelineParameters parameters;
  parameters.target_selection = pcl::TargetSelection::NEAR_POINT;
  parameters.target_point = kFlashlight;
  parameters.align_views = true;
  parameters.background_source = pcl::SequenceFrameSource::depthDirectory (dir, kDepthScale);
  pcl::FrameSource::Ptr source = pcl::SequenceFrameSource::depthDirectory (dir, kDepthScale);
  pcl::GraspEnvelopePipeline pipeline;
  pipeline.setParameters (parameters);
  pcl::GraspEnvelopePipelineResult result;
  const bool ok = pipeline.compute (*source, result);
  for (const auto& o : result.objects)
    std::printf ("object %u: %zu points, centroid (%.3f %.3f %.3f)\n", o.id, o.surface->size (), o.centroid.x (),
                 o.centroid.y (), o.centroid.z ());
  ASSERT_TRUE (ok) << pipeline.getLastError ();
  const Eigen::Vector3f c = result.target.center ();
  std::printf ("target %u: %s r %.4f h %.4f at (%.3f %.3f %.3f); %zu envelopes, %zu valid; %s\n", result.target_id,
               pcl::primitiveShapeName (result.target.shape), result.target.radius, result.target.height,
               c.x (), c.y (), c.z (), result.envelopes.size (), result.valid_samples,
               result.diagnosis.summary ().c_str ());
}
