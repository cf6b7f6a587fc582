// Camera tracking: TSDFTracker (point-to-plane ICP against the rendered model, direct SDF
// alignment) against a frame-to-frame pcl::IterativeClosestPoint and
// pcl::GeneralizedIterativeClosestPoint baseline, in one run.
//
// Benchmarks (per-frame time): each formulation tracks 7-Scenes frame 10 against the volume
// fused from frames 0–9 (10 mm) from the true pose of frame 9; the baselines register frame 10
// to frame 9 (clouds on a 2 cm voxel grid).
//
// Figures (`bench_tracking --figures [N]`): the first N (default 90) 7-Scenes RedKitchen frames
// (10 Hz) and a simulated hand-held arc (30 frames, Xtion noise model) tracked and fused frame
// by frame (10 mm), started at the first true pose; per method: ATE (RMSE of the positions after
// a rigid Umeyama alignment), RPE (RMS of the frame-to-frame translation and rotation errors),
// lost frames, median tracking and integration ms per frame.
#include <pcl_grasp_envelope/io/frame_sequence.h>
#include <pcl_grasp_envelope/simulation/scene_simulator.h>
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>
#include <pcl_grasp_envelope/tsdf/tsdf_tracker.h>

#include <pcl/filters/voxel_grid.h>
#include <pcl/registration/gicp.h>
#include <pcl/registration/icp.h>

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

namespace
{

using Clock = std::chrono::steady_clock;

double
msSince (Clock::time_point t0)
{
  return std::chrono::duration<double, std::milli> (Clock::now () - t0).count ();
}

struct Sequence
{
  std::string name;
  std::vector<pcl::ProjectiveFrame> frames; // camera_to_map = the true pose
  std::string error;
};

pcl::ProjectiveFrame
toFrame (const pcl::PointCloud<pcl::PointXYZRGBL>& cloud, const pcl::CameraIntrinsics& k,
         const Eigen::Isometry3f& truth)
{
  pcl::ProjectiveFrame f;
  pcl::ProjectiveFrame::fromOrganizedCloud (cloud, f, pcl::ProjectiveFrame::DEPTH_ONLY);
  f.intrinsics = k;
  f.camera_to_map = truth;
  return f;
}

Sequence
redkitchen (std::size_t n)
{
  Sequence s;
  s.name = "7scenes_redkitchen, " + std::to_string (n) + " frames";
  pcl::FrameSequence seq;
  seq.setMaxFrames (n);
  if (!seq.openDepthDirectory (std::string (PCL_GE_TEST_DATA) + "/7scenes_redkitchen/frames",
                               pcl::CameraIntrinsics (585.f, 585.f, 320.f, 240.f, 640, 480), 1000.f))
  {
    s.error = seq.getLastError ();
    return s;
  }
  pcl::SensorFrame f;
  for (std::size_t i = 0; i < seq.size (); ++i)
  {
    if (!seq.readFrame (i, f))
    {
      s.error = seq.getLastError ();
      return s;
    }
    s.frames.push_back (toFrame (*f.cloud, f.intrinsics, f.camera_to_map));
  }
  return s;
}

Sequence
simulated (int n)
{
  Sequence s;
  s.name = "simulated hand-held arc (shelf, seed 1), " + std::to_string (n) + " frames";
  pcl::SceneSimulator sim;
  sim.setCameraMode (pcl::SimulatedCameraMode::HANDHELD);
  sim.setNumFrames (n);
  pcl::SimulatedScene scene;
  if (!sim.compute (scene))
  {
    s.error = sim.getLastError ();
    return s;
  }
  for (const auto& f : scene.frames)
    s.frames.push_back (toFrame (*f.cloud, scene.intrinsics, f.camera_to_map));
  return s;
}

float g_voxel = 0.01f; // --figures --voxel

pcl::SparseTSDFVolume::Ptr
makeVolume ()
{
  pcl::SparseTSDFVolume::Parameters p;
  p.voxel_size = g_voxel;
  p.truncation_distance = 4.f * g_voxel;
  return std::make_shared<pcl::SparseTSDFVolume> (p);
}

pcl::PointCloud<pcl::PointXYZ>::Ptr
voxelCloud (const pcl::ProjectiveFrame& f, float leaf)
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr all (new pcl::PointCloud<pcl::PointXYZ>);
  for (int v = 0; v < f.height; ++v)
    for (int u = 0; u < f.width; ++u)
    {
      const float z = f.depth[static_cast<std::size_t> (u) + static_cast<std::size_t> (f.width) * v];
      if (std::isfinite (z) && z > 0.1f && z < 4.f)
      {
        const Eigen::Vector3f p
          = f.intrinsics.backProject (static_cast<float> (u), static_cast<float> (v), z);
        all->push_back (pcl::PointXYZ (p.x (), p.y (), p.z ()));
      }
    }
  pcl::PointCloud<pcl::PointXYZ>::Ptr out (new pcl::PointCloud<pcl::PointXYZ>);
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setLeafSize (leaf, leaf, leaf);
  grid.setInputCloud (all);
  grid.filter (*out);
  return out;
}

// Frame-to-frame registration of \a source onto \a target (camera frames): the motion of the
// source camera in the target camera's frame.
template <typename Registration>
Eigen::Isometry3f
registerFrames (Registration& reg, const pcl::PointCloud<pcl::PointXYZ>::Ptr& source,
                const pcl::PointCloud<pcl::PointXYZ>::Ptr& target, const Eigen::Isometry3f& guess,
                bool& converged)
{
  reg.setInputSource (source);
  reg.setInputTarget (target);
  reg.setMaxCorrespondenceDistance (0.05);
  reg.setMaximumIterations (30);
  reg.setTransformationEpsilon (1e-8);
  pcl::PointCloud<pcl::PointXYZ> aligned;
  reg.align (aligned, guess.matrix ());
  converged = reg.hasConverged ();
  Eigen::Isometry3f t;
  t.matrix () = reg.getFinalTransformation ();
  t.linear () = Eigen::Quaternionf (t.linear ()).normalized ().toRotationMatrix ();
  return t;
}

// ------------------------------------------------------------------ trajectory figures
double
ate (const std::vector<Eigen::Isometry3f>& est, const std::vector<Eigen::Isometry3f>& truth)
{
  const Eigen::Index n = static_cast<Eigen::Index> (est.size ());
  if (n < 3)
    return std::nan ("");
  Eigen::Matrix3Xd a (3, n), b (3, n);
  for (Eigen::Index i = 0; i < n; ++i)
  {
    a.col (i) = est[i].translation ().cast<double> ();
    b.col (i) = truth[i].translation ().cast<double> ();
  }
  const Eigen::Matrix4d t = Eigen::umeyama (a, b, false);
  double sum = 0.0;
  for (Eigen::Index i = 0; i < n; ++i)
    sum += ((t.topLeftCorner<3, 3> () * a.col (i) + t.topRightCorner<3, 1> ()) - b.col (i)).squaredNorm ();
  return std::sqrt (sum / n);
}

// RMS translation (metres) and rotation (degrees) error of consecutive relative motions.
void
rpe (const std::vector<Eigen::Isometry3f>& est, const std::vector<Eigen::Isometry3f>& truth, double& trans,
     double& rot)
{
  double st = 0.0, sr = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 1; i < est.size (); ++i)
  {
    const Eigen::Isometry3f e
      = (truth[i - 1].inverse () * truth[i]).inverse () * (est[i - 1].inverse () * est[i]);
    st += e.translation ().squaredNorm ();
    const double a = Eigen::AngleAxisf (e.linear ()).angle () * 180.0 / M_PI;
    sr += a * a;
    ++n;
  }
  trans = n ? std::sqrt (st / n) : 0.0;
  rot = n ? std::sqrt (sr / n) : 0.0;
}

double
median (std::vector<double> v)
{
  if (v.empty ())
    return 0.0;
  std::nth_element (v.begin (), v.begin () + v.size () / 2, v.end ());
  return v[v.size () / 2];
}

void
printRow (const std::string& method, const std::vector<Eigen::Isometry3f>& est,
          const std::vector<Eigen::Isometry3f>& truth, std::size_t lost, double track_ms, double fuse_ms)
{
  double rt = 0.0, rr = 0.0;
  rpe (est, truth, rt, rr);
  std::printf (
    "  %-16s ATE %6.1f mm  RPE %5.1f mm %5.2f deg  lost %3zu  track %6.1f ms/frame  integrate %6.1f "
    "ms/frame\n",
    method.c_str (), ate (est, truth) * 1000.0, rt * 1000.0, rr, lost, track_ms, fuse_ms);
}

pcl::TSDFTrackerParameters g_parameters; // --figures options

void
trackerFigures (const Sequence& s, pcl::TSDFTrackingMethod method)
{
  const auto volume = makeVolume ();
  pcl::TSDFTracker tracker (g_parameters);
  tracker.setMethod (method);
  tracker.setInputVolume (volume);
  tracker.setInitialPose (s.frames.front ().camera_to_map);
  std::vector<Eigen::Isometry3f> est, truth;
  std::vector<double> track_ms, fuse_ms;
  std::vector<std::size_t> lost;
  for (std::size_t i = 0; i < s.frames.size (); ++i)
  {
    pcl::ProjectiveFrame f = s.frames[i];
    pcl::TSDFTrackingResult r;
    const auto t0 = Clock::now ();
    const bool ok = tracker.track (f, r);
    track_ms.push_back (msSince (t0));
    if (!ok)
    {
      lost.push_back (i);
      continue;
    }
    f.camera_to_map = r.camera_to_map;
    const auto t1 = Clock::now ();
    volume->integrate (f);
    fuse_ms.push_back (msSince (t1));
    est.push_back (r.camera_to_map);
    truth.push_back (s.frames[i].camera_to_map);
  }
  printRow (method == pcl::TSDFTrackingMethod::SDF ? "tsdf sdf" : "tsdf p2plane", est, truth, lost.size (),
            median (track_ms), median (fuse_ms));
  if (!lost.empty ())
  {
    std::printf ("    lost frames:");
    for (std::size_t i : lost)
      std::printf (" %zu", i);
    std::printf ("\n");
  }
}

template <typename Registration>
void
baselineFigures (const Sequence& s, const std::string& name)
{
  std::vector<Eigen::Isometry3f> est (1, s.frames.front ().camera_to_map),
    truth (1, s.frames.front ().camera_to_map);
  std::vector<double> ms;
  std::size_t failed = 0;
  auto previous = voxelCloud (s.frames.front (), 0.02f);
  Eigen::Isometry3f motion = Eigen::Isometry3f::Identity ();
  for (std::size_t i = 1; i < s.frames.size (); ++i)
  {
    auto current = voxelCloud (s.frames[i], 0.02f);
    Registration reg;
    bool converged = false;
    const auto t0 = Clock::now ();
    const Eigen::Isometry3f rel = registerFrames (reg, current, previous, motion, converged);
    ms.push_back (msSince (t0));
    failed += !converged;
    motion = converged ? rel : Eigen::Isometry3f::Identity ();
    est.push_back (est.back () * motion);
    truth.push_back (s.frames[i].camera_to_map);
    previous = current;
  }
  printRow (name, est, truth, failed, median (ms), 0.0);
}

int
figures (std::size_t n, const std::string& methods, bool baselines)
{
  std::printf ("machine load (1, 5, 15 min):");
  if (FILE* f = std::fopen ("/proc/loadavg", "r"))
  {
    double a, b, c;
    if (std::fscanf (f, "%lf %lf %lf", &a, &b, &c) == 3)
      std::printf (" %.2f %.2f %.2f", a, b, c);
    std::fclose (f);
  }
  std::printf ("\n");
  for (const Sequence& s : {redkitchen (n), simulated (30)})
  {
    if (!s.error.empty ())
    {
      std::printf ("%s: skipped (%s)\n", s.name.c_str (), s.error.c_str ());
      continue;
    }
    std::printf (
      "%s (%.0f mm voxels; ICP baselines frame to frame on 2 cm voxels, 'lost' = not converged):\n",
      s.name.c_str (), g_voxel * 1000.0);
    if (methods != "point-to-plane")
      trackerFigures (s, pcl::TSDFTrackingMethod::SDF);
    if (methods != "sdf")
      trackerFigures (s, pcl::TSDFTrackingMethod::POINT_TO_PLANE);
    if (!baselines)
      continue;
    baselineFigures<pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ>> (s, "pcl icp");
    baselineFigures<pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ>> (s, "pcl gicp");
  }
  return 0;
}

// ------------------------------------------------------------------ benchmarks
constexpr std::size_t kModelFrames = 10;

const Sequence&
benchSequence ()
{
  static const Sequence s = redkitchen (kModelFrames + 1);
  return s;
}

void
BM_track (benchmark::State& state, pcl::TSDFTrackingMethod method)
{
  const Sequence& s = benchSequence ();
  if (!s.error.empty () || s.frames.size () <= kModelFrames)
  {
    state.SkipWithError (("7-Scenes frames: " + s.error).c_str ());
    return;
  }
  const auto volume = makeVolume ();
  for (std::size_t i = 0; i < kModelFrames; ++i)
    volume->integrate (s.frames[i]);
  pcl::TSDFTracker tracker;
  tracker.setMethod (method);
  tracker.setInputVolume (volume);
  const pcl::ProjectiveFrame& frame = s.frames[kModelFrames];
  const Eigen::Isometry3f guess = s.frames[kModelFrames - 1].camera_to_map;
  pcl::TSDFTrackingResult r;
  tracker.track (frame, guess, r); // meshes the model once (the point-to-plane renderer)
  for (auto _ : state)
  {
    tracker.track (frame, guess, r);
    benchmark::DoNotOptimize (r.camera_to_map);
  }
  const Eigen::Isometry3f e = s.frames[kModelFrames].camera_to_map.inverse () * r.camera_to_map;
  state.counters["error_mm"] = e.translation ().norm () * 1000.0;
  state.counters["iterations"] = r.iterations;
}

template <typename Registration>
void
BM_frame_to_frame (benchmark::State& state)
{
  const Sequence& s = benchSequence ();
  if (!s.error.empty () || s.frames.size () <= kModelFrames)
  {
    state.SkipWithError (("7-Scenes frames: " + s.error).c_str ());
    return;
  }
  const auto target = voxelCloud (s.frames[kModelFrames - 1], 0.02f);
  const auto source = voxelCloud (s.frames[kModelFrames], 0.02f);
  Eigen::Isometry3f rel = Eigen::Isometry3f::Identity ();
  for (auto _ : state)
  {
    Registration reg;
    bool converged = false;
    rel = registerFrames (reg, source, target, Eigen::Isometry3f::Identity (), converged);
    benchmark::DoNotOptimize (rel);
  }
  const Eigen::Isometry3f truth
    = s.frames[kModelFrames - 1].camera_to_map.inverse () * s.frames[kModelFrames].camera_to_map;
  state.counters["error_mm"] = (truth.inverse () * rel).translation ().norm () * 1000.0;
  state.counters["points"] = static_cast<double> (source->size ());
}

void
BM_integrate (benchmark::State& state)
{
  const Sequence& s = benchSequence ();
  if (!s.error.empty () || s.frames.size () <= kModelFrames)
  {
    state.SkipWithError (("7-Scenes frames: " + s.error).c_str ());
    return;
  }
  for (auto _ : state)
  {
    state.PauseTiming ();
    const auto volume = makeVolume ();
    for (std::size_t i = 0; i + 1 < kModelFrames; ++i)
      volume->integrate (s.frames[i]);
    state.ResumeTiming ();
    volume->integrate (s.frames[kModelFrames - 1]);
  }
}

} // namespace

BENCHMARK_CAPTURE (BM_track, sdf, pcl::TSDFTrackingMethod::SDF)->Unit (benchmark::kMillisecond);
BENCHMARK_CAPTURE (BM_track, point_to_plane, pcl::TSDFTrackingMethod::POINT_TO_PLANE)
  ->Unit (benchmark::kMillisecond);
BENCHMARK_TEMPLATE (BM_frame_to_frame, pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ>)
  ->Unit (benchmark::kMillisecond);
BENCHMARK_TEMPLATE (BM_frame_to_frame, pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ>)
  ->Unit (benchmark::kMillisecond);
BENCHMARK (BM_integrate)->Unit (benchmark::kMillisecond);

int
main (int argc, char** argv)
{
  // bench_tracking --figures [N] [--methods sdf|point-to-plane|all] [--no-baselines] [--step S]
  //   [--iterations FINEST,MIDDLE,COARSEST] [--tukey] [--scale C] [--no-depth-weighting] [--voxel M]
  if (argc >= 2 && std::string (argv[1]) == "--figures")
  {
    std::size_t n = 90;
    std::string methods = "all";
    bool baselines = true;
    for (int i = 2; i < argc; ++i)
    {
      const std::string a = argv[i];
      const char* next = i + 1 < argc ? argv[i + 1] : "";
      if (a == "--methods")
        methods = next, ++i;
      else if (a == "--no-baselines")
        baselines = false;
      else if (a == "--step")
        g_parameters.pixel_step = std::atoi (next), ++i;
      else if (a == "--voxel")
        g_voxel = static_cast<float> (std::atof (next)), ++i;
      else if (a == "--scale")
        g_parameters.loss_scale = static_cast<float> (std::atof (next)), ++i;
      else if (a == "--tukey")
        g_parameters.loss = pcl::TSDFTrackingLoss::TUKEY;
      else if (a == "--no-depth-weighting")
        g_parameters.depth_weighting = false;
      else if (a == "--iterations")
      {
        g_parameters.iterations.clear ();
        for (const char* p = next; *p;)
        {
          char* end = nullptr;
          g_parameters.iterations.push_back (static_cast<int> (std::strtol (p, &end, 10)));
          p = *end == ',' ? end + 1 : end;
        }
        ++i;
      }
      else if (std::isdigit (static_cast<unsigned char> (a[0])))
        n = static_cast<std::size_t> (std::strtoul (a.c_str (), nullptr, 10));
      else
      {
        std::fprintf (stderr, "bench_tracking: unknown option %s\n", a.c_str ());
        return 2;
      }
    }
    return figures (n, methods, baselines);
  }
  benchmark::Initialize (&argc, argv);
  benchmark::RunSpecifiedBenchmarks ();
  benchmark::Shutdown ();
  return 0;
}
