// The pipeline's next-view step on a single simulated view: when the conservative rule leaves
// fewer envelopes than asked because unknown space blocks otherwise valid samples, the
// proposed camera must lie within the sensor's range of the target, outside the scene's
// surface, away from the camera that took the view, and must have the blocking cells it
// claims to observe in front of it and within range (checked here from the geometry alone).
#include <pcl_grasp_envelope/pipeline/grasp_envelope_pipeline.h>
#include <pcl_grasp_envelope/simulation/simulator_frame_source.h>

#include <pcl/common/io.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <limits>
#include <vector>

namespace fs = std::filesystem;

namespace
{

// The first frame of a simulator source.
class FirstFrame : public pcl::FrameSource
{
public:
  explicit FirstFrame (const pcl::SceneSimulator& sim) : source_ (sim) {}
  bool open () override
  {
    given_ = false;
    return source_.open ();
  }
  bool next (pcl::SensorFrame& frame) override
  {
    if (given_ || !source_.next (frame))
      return false;
    given_ = true;
    return true;
  }
  std::size_t size () const override { return 1; }
  bool hasInstanceLabels () const override { return true; }
  bool hasPoses () const override { return true; }
  std::string describe () const override { return "first frame of " + source_.describe (); }

private:
  pcl::SimulatorFrameSource source_;
  bool given_ = false;
};

} // namespace

TEST (GraspEnvelopePipeline, SingleViewProposesANextViewThatSeesTheBlockingCells)
{
  pcl::SceneSimulator sim;
  sim.setSeed (1);
  sim.setNumObjects (5);
  FirstFrame source (sim);
  pcl::GraspEnvelopePipeline pipeline;
  pcl::GraspEnvelopePipelineParameters p; // conservative: unknown space blocks palm and fingers
  p.max_envelopes = 50;                   // more than one view can give, so the step runs
  p.cache_directory = (fs::path (PCL_GE_BINARY_DIR) / "cache").string ();
  pipeline.setParameters (p);
  pcl::GraspEnvelopePipelineResult r;
  ASSERT_TRUE (pipeline.compute (source, r)) << pipeline.getLastError ();
  ASSERT_LT (r.envelopes.size (), p.max_envelopes);
  ASSERT_TRUE (r.diagnosis.available);
  // One view leaves the target's far side unseen: unknown cells block samples there.
  ASSERT_GT (r.diagnosis.blocking_unknown_cells, 0u) << r.diagnosis.summary ();
  ASSERT_TRUE (r.next_view_planned);
  ASSERT_EQ (r.stages.back ().name, "next view");
  ASSERT_TRUE (r.next_view.found) << r.next_view.reason;

  const Eigen::Isometry3f& cam = r.next_view.best.camera_to_map;
  const Eigen::Vector3f eye = cam.translation ();
  const Eigen::Vector3f target = r.target.center ();
  const float distance = (eye - target).norm ();
  EXPECT_GE (distance, p.next_view_min_range - 1e-3f);
  EXPECT_LE (distance, p.next_view_max_range + 1e-3f);
  // It looks at the target: the optical axis passes within a centimetre of its centre.
  const Eigen::Vector3f axis = cam.linear ().col (2);
  EXPECT_LT ((target - eye - axis.dot (target - eye) * axis).norm (), 0.01f);
  // Not inside the scene: no fused surface vertex within two cells of the camera.
  ASSERT_TRUE (r.mesh);
  pcl::PointCloud<pcl::PointXYZ> vertices;
  pcl::fromPCLPointCloud2 (r.mesh->cloud, vertices);
  float nearest = std::numeric_limits<float>::infinity ();
  for (const auto& v : vertices)
    nearest = std::min (nearest, (v.getVector3fMap () - eye).norm ());
  EXPECT_GT (nearest, 2.f * p.resolution);
  // A different view: at least 10° (at the target) from the camera that took the frame.
  ASSERT_EQ (r.camera_poses.size (), 1u);
  const Eigen::Vector3f from_now = (r.camera_poses[0].translation () - target).normalized ();
  EXPECT_LT (from_now.dot ((eye - target).normalized ()),
             std::cos (10.f * static_cast<float> (M_PI) / 180.f));
  // The cells it claims to observe: at least that many blocking centres lie in front of the
  // camera within the sensor range (a necessary condition, from geometry alone).
  std::size_t in_front = 0;
  for (const auto& c : r.diagnosis.blocking_unknown_centres)
  {
    const Eigen::Vector3f q = cam.inverse () * c;
    if (q.z () >= p.next_view_min_range - p.resolution && q.z () <= p.next_view_max_range + p.resolution)
      ++in_front;
  }
  EXPECT_GT (r.next_view.best.observed, 0u);
  EXPECT_GE (in_front, r.next_view.best.observed);
  // It sees more of them than the camera that already looked.
  ASSERT_EQ (r.next_view.current_views.size (), 1u);
  EXPECT_GT (r.next_view.best.observed, r.next_view.current_views[0].observed);
}
