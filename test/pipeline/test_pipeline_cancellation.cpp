// GraspEnvelopePipeline's cancel callback: asked after every frame and before the
// collision-map and envelope steps; a cancelled run fails with "cancelled" at the step it was in.
#include <pcl_grasp_envelope/pipeline/grasp_envelope_pipeline.h>
#include <pcl_grasp_envelope/simulation/simulator_frame_source.h>

#include <gtest/gtest.h>

#include <filesystem>

TEST (GraspEnvelopePipelineCancel, StopsAfterTheRequestedFrame)
{
  pcl::SimulatorFrameSource source; // three frames
  pcl::GraspEnvelopePipeline pipeline;
  pcl::GraspEnvelopePipelineParameters p;
  p.cache_directory = (std::filesystem::path (PCL_GE_BINARY_DIR) / "cache").string ();
  pipeline.setParameters (p);
  std::size_t frames_seen = 0;
  pipeline.setProgressCallback ([&] (std::size_t done, std::size_t) { frames_seen = done; });
  int asked = 0;
  pipeline.setCancelCallback ([&] { return ++asked == 2; });
  pcl::GraspEnvelopePipelineResult result;
  EXPECT_FALSE (pipeline.compute (source, result));
  EXPECT_TRUE (pcl::grasp_envelope::isCancelledError (pipeline.getLastError ())) << pipeline.getLastError ();
  EXPECT_NE (pipeline.getLastError ().find ("after 2 frames"), std::string::npos) << pipeline.getLastError ();
  EXPECT_EQ (pipeline.getFailedStep (), pcl::GraspEnvelopePipeline::Step::FUSE);
  EXPECT_EQ (asked, 2);
  EXPECT_EQ (frames_seen, 2u);
  EXPECT_EQ (result.num_frames, 2u);
  EXPECT_TRUE (result.envelopes.empty ());
}

TEST (GraspEnvelopePipelineCancel, StopsBeforeTheCollisionMapAfterTheFrames)
{
  pcl::SimulatorFrameSource source;
  pcl::GraspEnvelopePipeline pipeline;
  pcl::GraspEnvelopePipelineParameters p;
  p.cache_directory = (std::filesystem::path (PCL_GE_BINARY_DIR) / "cache").string ();
  pipeline.setParameters (p);
  int asked = 0;
  pipeline.setCancelCallback ([&] { return ++asked == 4; }); // three frames, then the map step
  pcl::GraspEnvelopePipelineResult result;
  EXPECT_FALSE (pipeline.compute (source, result));
  EXPECT_EQ (pipeline.getLastError (), pcl::grasp_envelope::kCancelledMessage);
  EXPECT_EQ (pipeline.getFailedStep (), pcl::GraspEnvelopePipeline::Step::OBTAIN_COLLISION_MAP);
  EXPECT_EQ (result.num_frames, 3u);
  EXPECT_TRUE (result.envelopes.empty ());
}
