// The pipeline's conservative default against the simulator's ground truth: with one and with
// three views, objects and parts of objects hide behind the target; every posture the
// envelopes list must be free of the true meshes, hidden parts included. The check is the
// test oracle (support/gripper_oracle.h), which shares no code with the collision pass.
#include <pcl_grasp_envelope/pipeline/grasp_envelope_pipeline.h>
#include <pcl_grasp_envelope/simulation/simulator_frame_source.h>

#include <pcl/kdtree/kdtree_flann.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "support/gripper_oracle.h"

namespace fs = std::filesystem;

namespace
{

// The first `n` frames of a simulator source.
class FirstFrames : public pcl::FrameSource
{
public:
  FirstFrames (const pcl::SceneSimulator& sim, std::size_t n) : source_ (sim), n_ (n) {}
  bool open () override
  {
    given_ = 0;
    return source_.open ();
  }
  bool next (pcl::SensorFrame& frame) override
  {
    if (given_ >= n_ || !source_.next (frame))
      return false;
    frames_.push_back (frame);
    ++given_;
    return true;
  }
  std::size_t size () const override { return std::min (n_, source_.size ()); }
  bool hasInstanceLabels () const override { return true; }
  bool hasPoses () const override { return true; }
  std::string describe () const override
  {
    return "first " + std::to_string (n_) + " of " + source_.describe ();
  }

  const pcl::SimulatorFrameSource& source () const { return source_; }
  const std::vector<pcl::SensorFrame>& frames () const { return frames_; }

private:
  pcl::SimulatorFrameSource source_;
  std::size_t n_, given_ = 0;
  std::vector<pcl::SensorFrame> frames_;
};

// Points on the triangles of `mesh` about `spacing` apart, inside `region`.
void
sampleMesh (const pcl::IndexedTriangleMesh& mesh, float spacing, const Eigen::AlignedBox3f& region,
            std::vector<Eigen::Vector3f>& points)
{
  for (const auto& t : mesh.triangles)
  {
    const Eigen::Vector3f a = mesh.vertices[t[0]], b = mesh.vertices[t[1]], c = mesh.vertices[t[2]];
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
        const Eigen::Vector3f p
          = a + (static_cast<float> (i) / n) * (b - a) + (static_cast<float> (j) / n) * (c - a);
        if (region.contains (p))
          points.push_back (p);
      }
  }
}

// True when some frame measured a depth within 1 cm of the point's depth at its pixel.
bool
seenBySomeFrame (const std::vector<pcl::SensorFrame>& frames, const Eigen::Vector3f& p)
{
  for (const auto& f : frames)
  {
    const Eigen::Vector3f c = f.camera_to_map.inverse () * p;
    if (!(c.z () > 0.f))
      continue;
    const int u = static_cast<int> (std::lround (f.intrinsics.fx * c.x () / c.z () + f.intrinsics.cx));
    const int v = static_cast<int> (std::lround (f.intrinsics.fy * c.y () / c.z () + f.intrinsics.cy));
    if (u < 0 || v < 0 || u >= static_cast<int> (f.cloud->width) || v >= static_cast<int> (f.cloud->height))
      continue;
    const float d = f.cloud->at (u, v).z;
    if (std::isfinite (d) && std::abs (d - c.z ()) < 0.01f)
      return true;
  }
  return false;
}

struct Outcome
{
  std::size_t envelopes = 0, postures = 0, hidden_points = 0, quality = 0;
  std::size_t colliding = 0; ///< postures with a true point in the palm or under a finger
};

// Runs the pipeline on the first `views` frames of a simulated shelf and checks every listed
// posture against the true meshes: with the default (conservative) rule every posture must be
// free; with `unknown_free` (the optimistic rule) the colliding ones are only counted.
Outcome
checkScene (int seed, int objects, std::size_t views, bool unknown_free = false)
{
  Outcome out;
  pcl::SceneSimulator sim;
  sim.setSeed (static_cast<std::uint64_t> (seed));
  sim.setNumObjects (objects);
  FirstFrames source (sim, views);
  pcl::GraspEnvelopePipeline pipeline;
  pcl::GraspEnvelopePipelineParameters p; // the defaults: unknown space occupied for palm and fingers
  EXPECT_TRUE (p.palm_unknown_occupied && p.fingers_unknown_occupied);
  if (unknown_free)
    p.palm_unknown_occupied = p.fingers_unknown_occupied = false;
  p.cache_directory = (fs::path (PCL_GE_BINARY_DIR) / "cache").string ();
  pipeline.setParameters (p);
  pcl::GraspEnvelopePipelineResult r;
  EXPECT_TRUE (pipeline.compute (source, r)) << pipeline.getLastError ();
  EXPECT_EQ (r.num_frames, views);
  const auto& scene = *source.source ().getScene ();

  // The true scene around the target, every part, seen or hidden.
  const auto* target = scene.object (scene.target_id);
  EXPECT_NE (target, nullptr);
  if (!target)
    return out;
  Eigen::AlignedBox3f region (target->primitive.center - Eigen::Vector3f::Constant (0.45f),
                              target->primitive.center + Eigen::Vector3f::Constant (0.45f));
  std::vector<Eigen::Vector3f> points;
  for (const auto& b : scene.background)
    sampleMesh (b.mesh, 0.005f, region, points);
  const std::size_t background_points = points.size ();
  for (const auto& o : scene.objects)
    sampleMesh (o.mesh, 0.005f, region, points);
  for (std::size_t i = background_points; i < points.size (); ++i)
    out.hidden_points += !seenBySomeFrame (source.frames (), points[i]);

  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& q : points)
    cloud->push_back (pcl::PointXYZ (q.x (), q.y (), q.z ()));
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud (cloud);
  const pcl_ge_test::OracleGripper g = pcl_ge_test::OracleGripper::fromJsonText (p.gripper.toJson ());
  // Only points within the gripper's bounding sphere can touch it.
  float reach = 0.f;
  for (int c = 0; c < 8; ++c)
  {
    const Eigen::Vector3f corner (c & 1 ? 0.5f : -0.5f, c & 2 ? 0.5f : -0.5f, c & 4 ? 0.5f : -0.5f);
    reach = std::max (reach, (g.palm_center + corner.cwiseProduct (g.palm_size)).norm ());
  }
  const float finger_reach = g.finger_length + 0.5f * g.finger_thickness + 1e-3f;
  reach = std::max (reach, g.finger_base + finger_reach + 0.5f * g.finger_width) + 0.01f;
  std::vector<int> near;
  std::vector<float> d2;
  out.envelopes = r.envelopes.size ();
  for (const auto& e : r.envelopes)
  {
    out.quality += e.quality;
    for (const auto& m : e.samples)
    {
      ++out.postures;
      const Eigen::Vector3f o = m.pose.translation ();
      tree.radiusSearch (pcl::PointXYZ (o.x (), o.y (), o.z ()), reach, near, d2);
      const Eigen::Isometry3f to_gripper = m.pose.inverse ();
      std::size_t palm = 0, fingers = 0;
      for (const int i : near)
      {
        const Eigen::Vector3f q = to_gripper * points[static_cast<std::size_t> (i)];
        palm += pcl_ge_test::palmHolds (g, q);
        // Points beyond the fingers' width or reach from both bases never meet a finger.
        if (std::abs (q.x ()) > 0.5f * g.finger_width + 1e-3f
            || (Eigen::Vector2f (q.y () - g.finger_base, q.z ()).norm () > finger_reach
                && Eigen::Vector2f (q.y () + g.finger_base, q.z ()).norm () > finger_reach))
          continue;
        // Every opening strictly inside the envelope's range, in steps of 0.01 rad.
        for (float a = e.q_min + 0.005f; a < e.q_max; a += 0.01f)
          if (pcl_ge_test::fingersHold (g, a, q))
          {
            ++fingers;
            break;
          }
      }
      out.colliding += palm + fingers > 0;
      if (unknown_free)
        continue;
      EXPECT_EQ (palm + fingers, 0u) << "seed " << seed << ", " << views << " views, envelope " << e.rank
                                     << ", sample (" << m.index[0] << ", " << m.index[1] << ", " << m.index[2]
                                     << "): " << palm << " true points in the palm, " << fingers
                                     << " under a finger";
      if (palm + fingers > 0)
        return out;
    }
  }
  std::printf ("seed %d, %d objects, %zu views, unknown %s: %zu envelopes, Q sum %zu, %zu postures checked, "
               "%zu colliding with the true meshes, %zu object points no view saw near the target%s%s\n",
               seed, objects, views, unknown_free ? "free" : "occupied", out.envelopes, out.quality,
               out.postures, out.colliding, out.hidden_points, r.reason.empty () ? "" : "; ",
               r.reason.c_str ());
  return out;
}

} // namespace

TEST (OcclusionSafety, OneViewPosturesAvoidHiddenObjects)
{
  // One view hides the back of every object and what stands behind the target.
  for (const int objects : {5, 8})
  {
    const Outcome o = checkScene (1, objects, 1);
    EXPECT_GT (o.hidden_points, 1000u);
    EXPECT_EQ (o.colliding, 0u);
  }
  // For comparison only (no expectation): the optimistic rule on the same single view.
  checkScene (1, 8, 1, true);
}

TEST (OcclusionSafety, ThreeViewPosturesAvoidHiddenObjects)
{
  const Outcome o = checkScene (1, 8, 3);
  EXPECT_GT (o.hidden_points, 200u);
  EXPECT_EQ (o.colliding, 0u);
  // The default scene: the conservative default still finds envelopes.
  const Outcome d = checkScene (1, 5, 3);
  EXPECT_GT (d.envelopes, 0u);
  EXPECT_GT (d.quality, 0u);
}
