// exploration
#include <pcl_grasp_envelope/io/depth_image.h>
#include <pcl_grasp_envelope/io/frame_source.h>
#include <pcl_grasp_envelope/io/pose_io.h>
#include <pcl_grasp_envelope/pipeline/grasp_envelope_pipeline.h>

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>
#include <set>
#include <map>
#include <tuple>
#include <cmath>

#include "support/gripper_oracle.h"
#include "support/test_data_path.h"

namespace fs = std::filesystem;

namespace
{

const std::string kScene = "7scenes_redkitchen";

class SelectedFrames : public pcl::FrameSource
{
public:
  SelectedFrames (std::string dir, std::vector<std::size_t> files, pcl::CameraIntrinsics k)
    : dir_ (std::move (dir)), files_ (std::move (files)), k_ (k)
  {
  }
  bool open () override
  {
    given_ = 0;
    if (!seq_.openDepthDirectory (dir_, k_, 1000.f))
      return keepError (seq_.getLastError ());
    return true;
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
  std::string describe () const override { return "selected 7-Scenes frames"; }

private:
  std::string dir_;
  std::vector<std::size_t> files_;
  pcl::CameraIntrinsics k_;
  pcl::FrameSequence seq_;
  std::size_t given_ = 0;
};


const Eigen::Vector3f kGravity (-8.874603550000000410e-03f, 9.044256210000000129e-01f, 4.265391829999999884e-01f);

std::string
framePath (std::size_t file, const char* suffix)
{
  char name[64];
  std::snprintf (name, sizeof (name), "frame-%06zu.%s", 3 * file, suffix);
  return pcl_ge_test::dataPath (kScene + "/frames/" + name);
}

// Points of frame files `files` within `radius` of `centre`, every `step`-th pixel.
std::size_t
loadPoints (const std::vector<std::size_t>& files, const Eigen::Vector3f& centre, float radius, int step,
            std::vector<Eigen::Vector3f>& out, std::vector<std::uint16_t>* frame_of = nullptr)
{
  std::size_t total = 0;
  for (const std::size_t f : files)
  {
    pcl::RawDepthImage depth;
    Eigen::Isometry3f pose;
    if (!pcl::readDepthPNG (framePath (f, "depth.png"), depth) || !pcl::readPoseMatrixFile (framePath (f, "pose.txt"), pose))
      continue;
    for (int v = 0; v < depth.height; v += step)
      for (int u = 0; u < depth.width; u += step)
      {
        const std::uint16_t raw = depth.data[v * depth.width + u];
        if (raw == 0 || raw == 65535)
          continue;
        ++total;
        const float z = raw * 1e-3f;
        const Eigen::Vector3f p = pose * Eigen::Vector3f ((u - 320.f) * z / 585.f, (v - 240.f) * z / 585.f, z);
        if ((p - centre).squaredNorm () < radius * radius)
        {
          out.push_back (p);
          if (frame_of)
            frame_of->push_back (static_cast<std::uint16_t> (f));
        }
      }
  }
  return total;
}

} // namespace

TEST (SevenScenesLeaveViewsOut, Explore)
{
  PCL_GE_REQUIRE_DATA (kScene + "/frames");
  const char* env = std::getenv ("EXPLORE");
  if (!env)
    GTEST_SKIP ();
  std::size_t start = 0, stride = 3, count = 5;
  bool free = false;
  float tx = 0, ty = 0, tz = 0;
  int near = std::sscanf (env, "%zu %zu %zu %d %f %f %f", &start, &stride, &count, (int*)&free, &tx, &ty, &tz);
  std::vector<std::size_t> files;
  for (std::size_t i = 0; i < count; ++i)
    files.push_back (start + i * stride);
  SelectedFrames source (pcl_ge_test::dataPath (kScene + "/frames"), files,
                         pcl::CameraIntrinsics (585.f, 585.f, 320.f, 240.f, 640, 480));
  pcl::GraspEnvelopePipelineParameters p;
  p.use_instance_labels = false;
  p.up = -Eigen::Vector3f (-8.874603550000000410e-03f, 9.044256210000000129e-01f, 4.265391829999999884e-01f);
  p.cache_directory = (fs::path (PCL_GE_BINARY_DIR) / "cache").string ();
  if (free)
    p.palm_unknown_occupied = p.fingers_unknown_occupied = false;
  if (near == 7)
  {
    p.target_selection = pcl::TargetSelection::NEAR_POINT;
    p.target_point = Eigen::Vector3f (tx, ty, tz);
  }
  pcl::GraspEnvelopePipeline pipeline;
  pipeline.setParameters (p);
  pcl::GraspEnvelopePipelineResult r;
  ASSERT_TRUE (pipeline.compute (source, r)) << pipeline.getLastError ();
  for (const auto& o : r.objects)
  {
    const Eigen::Vector3f s = o.bounds.sizes ();
    if ((o.centroid - Eigen::Vector3f (-0.711f, -0.137f, 1.953f)).norm () < 0.4f)
      std::printf ("object %u: %zu pts centroid %.3f %.3f %.3f size %.3f %.3f %.3f\n", o.id, o.surface->size (),
                   o.centroid.x (), o.centroid.y (), o.centroid.z (), s.x (), s.y (), s.z ());
  }
  std::printf ("target %u r %.3f h %.3f at %.3f %.3f %.3f; %zu envelopes valid %zu; %s\n", r.target_id,
               r.target.radius, r.target.height, r.target.center ().x (), r.target.center ().y (),
               r.target.center ().z (), r.envelopes.size (), r.valid_samples, r.reason.c_str ());
  {
    const Eigen::Isometry3f tp = r.target.pose.inverse ();
    for (const auto& o : r.objects)
    {
      float best = 1e9f, bz = 0, zmin = 1e9f, zmax = -1e9f;
      for (const auto& q : *o.surface)
      {
        const Eigen::Vector3f l = tp * q.getVector3fMap ();
        if (l.head<2> ().norm () < 0.35f)
        {
          zmin = std::min (zmin, l.z ());
          zmax = std::max (zmax, l.z ());
        }
        if (l.head<2> ().norm () < best)
        {
          best = l.head<2> ().norm ();
          bz = l.z ();
        }
      }
      if (best < 0.35f)
        std::printf ("  object %u (%zu pts): nearest radial %.3f at height %.3f; heights within 0.35: %.3f..%.3f\n", o.id,
                     o.surface->size (), best, bz, zmin, zmax);
    }
  }
  for (const auto& e : r.envelopes)
    std::printf ("  envelope %d Q %zu q [%.3f %.3f]\n", e.rank, e.quality, e.q_min, e.q_max);
  if (!std::getenv ("ORACLE"))
    return;
  std::vector<Eigen::Vector3f> pts;
  const bool all = std::atoi (std::getenv ("ORACLE")) == 2;
  std::vector<std::size_t> use = files;
  if (all)
  {
    use.clear ();
    for (std::size_t f = 0; f < 334; ++f)
      use.push_back (f);
  }
  loadPoints (use, r.target.center (), 0.4f, all ? 4 : 1, pts);
  // dedupe at 3 mm
  {
    std::set<std::tuple<int, int, int>> seen;
    std::vector<Eigen::Vector3f> kept;
    for (const auto& q : pts)
      if (seen.emplace (int (std::floor (q.x () / 0.003f)), int (std::floor (q.y () / 0.003f)), int (std::floor (q.z () / 0.003f))).second)
        kept.push_back (q);
    pts.swap (kept);
  }
  const Eigen::Isometry3f to_prim = r.target.pose.inverse ();
  std::vector<std::uint8_t> is_target;
  std::size_t nt = 0;
  for (const auto& q : pts)
  {
    const Eigen::Vector3f l = to_prim * q;
    const bool t = l.head<2> ().norm () < r.target.radius + 0.02f && l.z () > -0.5f * r.target.height + 0.01f
                   && l.z () < 0.5f * r.target.height + 0.02f;
    is_target.push_back (t);
    nt += t;
  }
  std::printf ("%zu points, %zu target\n", pts.size (), nt);
  {
    std::map<int, int> hist;
    for (const auto& q : pts)
    {
      const Eigen::Vector3f l = to_prim * q;
      if (l.head<2> ().norm () > 0.06f && l.head<2> ().norm () < 0.3f && std::abs (l.z ()) < 0.15f)
        ++hist[int (std::floor (l.z () / 0.005f))];
    }
    for (const auto& [b, n] : hist)
      std::printf ("height %.3f: %d\n", b * 0.005f, n);
    if (std::getenv ("HIST"))
      return;
  }
  const auto g = pcl_ge_test::OracleGripper::fromJsonText (p.gripper.toJson ());
  const auto dims = r.primitive.getDimensions ();
  std::vector<int> valid_k (dims[2], 0), valid_d (dims[0], 0), palmfree_k (dims[2], 0), contact_k (dims[2], 0);
  for (int i = 0; i < dims[0]; ++i)
    for (int k = 0; k < dims[2]; ++k)
      for (int j = 0; j < dims[1]; ++j)
      {
        const Eigen::Isometry3f pose = r.primitive.sampleMapPose ({i, j, k});
        const Eigen::Isometry3f inv = pose.inverse ();
        std::vector<Eigen::Vector3f> loc;
        std::vector<std::uint8_t> lt;
        bool palm = false;
        for (std::size_t n = 0; n < pts.size (); ++n)
        {
          const Eigen::Vector3f l = inv * pts[n];
          if (l.norm () > 0.25f)
            continue;
          if (pcl_ge_test::palmHolds (g, l))
          {
            palm = true;
            break;
          }
          loc.push_back (pts[n]);
          lt.push_back (is_target[n]);
        }
        if (palm)
          continue;
        ++palmfree_k[k];
        bool ok = false, any_contact = false;
        for (float q = g.q_open; q > 0.05f && !ok; q -= 0.04f)
        {
          const auto v = pcl_ge_test::checkPosture (g, pose, q, q, loc, lt, 0.f, 0.01f);
          any_contact |= v.contact;
          ok = v.finger_points == 0 && v.contact;
        }
        contact_k[k] += any_contact;
        valid_k[k] += ok;
        valid_d[i] += ok;
      }
  for (int k = 0; k < dims[2]; ++k)
    std::printf ("k %d: palm free %d, contact %d, valid %d\n", k, palmfree_k[k], contact_k[k], valid_k[k]);
  for (int i = 0; i < dims[0]; ++i)
    std::printf ("i %d: valid %d\n", i, valid_d[i]);
}
