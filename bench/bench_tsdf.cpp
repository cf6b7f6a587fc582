// TSDF benchmarks: integration of the 7scenes_redkitchen frames (ours vs Open3D's Scalable and
// Uniform TSDF volumes and its tensor VoxelBlockGrid, same frames, voxel size and truncation),
// ray casting a 640 × 480 depth
// + normal image (Embree on the mesh vs the TSDF ray-marching reference), and memory (bytes per
// voxel and per m² of surface; a synthetic 10 m × 3 m × 2.5 m shelf aisle at 5 mm).
//
//   build/bin/bench_tsdf --benchmark_filter=integrate --benchmark_repetitions=5 \
//       --benchmark_report_aggregates_only=true
//   /usr/bin/time -v build/bin/bench_tsdf --benchmark_filter=aisle   # peak RSS of the aisle
// Integration times are per frame (manual time; median_ms is the median over the 60 frames).
// Threads: PCL_GE_BENCH_THREADS (default 2) for ours and the peers. Open3D sizes its OpenMP
// loops from OMP_NUM_THREADS read at process start, so the program re-executes itself with
// OMP_NUM_THREADS set to that count when it differs; each row reports the threads it ran on
// ("threads", for Open3D its own utility::EstimateMaxThreads()). After the runs a summary
// gives, per voxel size, the median of the rows' median_ms and ours' speed-up over each peer.
#include <pcl_grasp_envelope/io/depth_image.h>
#include <pcl_grasp_envelope/io/frame_sequence.h>
#include <pcl_grasp_envelope/io/pose_io.h>
#include <pcl_grasp_envelope/raycast/raycast_scene.h>
#include <pcl_grasp_envelope/simulation/indexed_triangle_mesh.h>
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>
#include <pcl_grasp_envelope/tsdf/surface_raycaster.h>
#include <pcl_grasp_envelope/tsdf/tsdf_mesher.h>

#ifdef PCL_GE_HAVE_OPEN3D
#include "peers/open3d_tsdf_peer.h"
#endif

#include <pcl/console/print.h>

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <map>
#include <memory>
#include <omp.h>
#include <random>
#include <string>
#include <unistd.h>
#include <vector>

namespace
{

// Threads of ours and of the peers: 2 (the machine's cores), or PCL_GE_BENCH_THREADS (1 gives
// figures that suffer less from a machine shared with other jobs).
const int kThreads = []
{
  const char* env = std::getenv ("PCL_GE_BENCH_THREADS");
  return env && std::atoi (env) > 0 ? std::atoi (env) : 2;
}();
constexpr int kFrames = 60;         // the first 60 frames of the sequence
constexpr float kTruncVoxels = 4.f; // truncation 4 voxels (as the Open3D figures)
constexpr float kMaxDepth = 4.f;    // metres; Open3D's depth_trunc set the same
const pcl::CameraIntrinsics kKinect (585.f, 585.f, 320.f, 240.f, 640, 480);

struct Sequence
{
  std::vector<pcl::RawDepthImage> depth;
  std::vector<Eigen::Isometry3f> poses;
  std::string error;
};

const Sequence&
redkitchen ()
{
  static const Sequence seq = []
  {
    Sequence s;
    const std::string dir = std::string (PCL_GE_TEST_DATA) + "/7scenes_redkitchen/frames";
    std::vector<std::string> files;
    if (!pcl::listFilesWithSuffix (dir, ".depth.png", files, &s.error))
      return s;
    if (files.size () < static_cast<std::size_t> (kFrames))
    {
      s.error = "fewer than 60 frames in " + dir;
      return s;
    }
    files.resize (kFrames);
    for (const auto& f : files)
    {
      pcl::RawDepthImage image;
      Eigen::Isometry3f pose;
      const std::string pose_file
        = f.substr (0, f.size () - std::string (".depth.png").size ()) + ".pose.txt";
      if (!pcl::readDepthPNG (f, image, &s.error) || !pcl::readPoseMatrixFile (pose_file, pose, &s.error))
        return s;
      s.depth.push_back (std::move (image));
      s.poses.push_back (pose);
    }
    return s;
  }();
  return seq;
}

bool
haveData (benchmark::State& state)
{
  if (!redkitchen ().error.empty ())
  {
    state.SkipWithError (("7scenes_redkitchen: " + redkitchen ().error).c_str ());
    return false;
  }
  return true;
}

pcl::SparseTSDFVolume::Parameters
parameters (float voxel)
{
  pcl::SparseTSDFVolume::Parameters p;
  p.voxel_size = voxel;
  p.truncation_distance = kTruncVoxels * voxel;
  p.max_depth = kMaxDepth;
  p.num_threads = kThreads;
  return p;
}

pcl::SparseTSDFVolume::Ptr
fuseRedkitchen (float voxel)
{
  const Sequence& seq = redkitchen ();
  pcl::SparseTSDFVolume::Ptr volume (new pcl::SparseTSDFVolume (parameters (voxel)));
  volume->setIntrinsics (kKinect);
  for (std::size_t i = 0; i < seq.depth.size (); ++i)
  {
    volume->setInputDepthImage (seq.depth[i].data.data (), 640, 480, 1000.f);
    volume->setSensorPose (seq.poses[i]);
    volume->integrate ();
  }
  return volume;
}

double
medianOf (std::vector<double> v)
{
  std::sort (v.begin (), v.end ());
  return v.empty () ? 0.0
                    : (v.size () % 2 ? v[v.size () / 2] : 0.5 * (v[v.size () / 2 - 1] + v[v.size () / 2]));
}

using Clock = std::chrono::steady_clock;

std::string
rowName (float voxel, const char* who)
{
  return std::to_string (static_cast<int> (std::lround (voxel * 1000.f))) + "mm " + who;
}

// median_ms of every repetition of each integration row ("<voxel mm>mm <who>"), for the summary
// printed at the end.
std::map<std::string, std::vector<double>>&
integrationMedians ()
{
  static std::map<std::string, std::vector<double>> m;
  return m;
}

// One iteration integrates one frame; 60 iterations fuse the 60 frames into a fresh volume.
// Manual time: the reset between sequences is not timed.
// Prepare (untimed) converts the frame to a peer's own image type.
template <typename Reset, typename Prepare, typename Integrate>
void
runIntegration (benchmark::State& state, const std::string& row, Reset&& reset, Prepare&& prepare,
                Integrate&& integrate)
{
  std::vector<double> ms;
  std::size_t i = 0;
  reset ();
  for (auto _ : state)
  {
    prepare (i);
    const auto t0 = Clock::now ();
    integrate (i);
    const double s = std::chrono::duration<double> (Clock::now () - t0).count ();
    state.SetIterationTime (s);
    ms.push_back (1000.0 * s);
    if (++i == static_cast<std::size_t> (kFrames))
    {
      i = 0;
      reset ();
    }
  }
  state.counters["median_ms"] = medianOf (ms);
  integrationMedians ()[row].push_back (medianOf (ms));
}

// ------------------------------------------------------------------------- integration
void
BM_integrate (benchmark::State& state, float voxel)
{
  if (!haveData (state))
    return;
  const Sequence& seq = redkitchen ();
  pcl::SparseTSDFVolume::Ptr volume;
  runIntegration (
    state, rowName (voxel, "ours"),
    [&]
    {
      volume.reset (new pcl::SparseTSDFVolume (parameters (voxel)));
      volume->setIntrinsics (kKinect);
    },
    [] (std::size_t) {},
    [&] (std::size_t i)
    {
      volume->setInputDepthImage (seq.depth[i].data.data (), 640, 480, 1000.f);
      volume->setSensorPose (seq.poses[i]);
      if (!volume->integrate ())
        state.SkipWithError ("integrate failed");
    });
  state.counters["threads"] = kThreads;
  // Memory of the 60-frame volume: per allocated voxel, per observed voxel, per m² of surface.
  volume = fuseRedkitchen (voxel);
  pcl::TSDFMesher mesher;
  mesher.setInputVolume (volume);
  mesher.update ();
  std::vector<Eigen::Vector3f> v;
  std::vector<Eigen::Vector3i> t;
  mesher.getWeldedMesh (v, t);
  double area = 0.0;
  for (const auto& tri : t)
    area += 0.5 * (v[tri[1]] - v[tri[0]]).cross (v[tri[2]] - v[tri[0]]).norm ();
  const double bytes = static_cast<double> (volume->memoryUsage ());
  state.counters["MiB"] = bytes / (1024.0 * 1024.0);
  state.counters["blocks"] = static_cast<double> (volume->numBlocks ());
  state.counters["B_per_voxel"] = bytes / (volume->numBlocks () * double (pcl::TSDFBlock::kVoxels));
  state.counters["B_per_obs_voxel"] = bytes / static_cast<double> (volume->numObservedVoxels ());
  state.counters["block_B_per_voxel"] = sizeof (pcl::TSDFBlock) / double (pcl::TSDFBlock::kVoxels);
  state.counters["surface_m2"] = area;
  state.counters["MiB_per_m2"] = bytes / (1024.0 * 1024.0) / area;
}

#ifdef PCL_GE_HAVE_OPEN3D
enum class Peer
{
  SCALABLE,
  UNIFORM,
  VOXEL_BLOCK_GRID
};

void
BM_integrate_open3d (benchmark::State& state, float voxel, Peer kind)
{
  if (!haveData (state))
    return;
  const Sequence& seq = redkitchen ();
  std::unique_ptr<pcl_ge_bench::Open3DTSDFPeer> peer;
  long long blocks = -1;
  if (kind == Peer::SCALABLE)
    peer = pcl_ge_bench::Open3DTSDFPeer::scalable (voxel, kTruncVoxels * voxel);
  else if (kind == Peer::VOXEL_BLOCK_GRID)
    // 8³ blocks as ours; the hash map starts with room for 40000 (it grows when full).
    peer = pcl_ge_bench::Open3DTSDFPeer::voxelBlockGrid (voxel, kTruncVoxels * voxel, 8, 40000);
  else
  {
    // A dense grid over the whole kitchen does not fit at 5 mm (Open3D's voxel is 48 bytes):
    // a 256³ cube centred on the first frame's view centre, so its cost is a lower bound.
    const Eigen::Vector3f centre = seq.poses[0] * Eigen::Vector3f (0.f, 0.f, 1.2f);
    const float half = 128 * voxel;
    const double origin[3] = {centre.x () - half, centre.y () - half, centre.z () - half};
    peer = pcl_ge_bench::Open3DTSDFPeer::uniform (voxel, kTruncVoxels * voxel, 256, origin);
  }
  // Our timing includes the depth conversion; Open3D's RGBD image is made outside it.
  runIntegration (
    state,
    rowName (voxel, kind == Peer::SCALABLE  ? "open3d_scalable"
                    : kind == Peer::UNIFORM ? "open3d_uniform_256"
                                            : "open3d_voxel_block_grid"),
    [&]
    {
      blocks = std::max (blocks, peer->numBlocks ()); // of the fused sequence, before the reset
      peer->reset ();
    },
    [&] (std::size_t i) { peer->setFrame (seq.depth[i].data.data (), 640, 480, 1000.0, kMaxDepth); },
    [&] (std::size_t i)
    { peer->integrate (kKinect.fx, kKinect.fy, kKinect.cx, kKinect.cy, seq.poses[i].matrix ().data ()); });
  state.counters["threads"] = peer->threads ();
  if (blocks >= 0)
  {
    state.counters["blocks"] = static_cast<double> (blocks);
    state.counters["block_capacity"] = static_cast<double> (peer->blockCapacity ());
  }
}
#endif

// ------------------------------------------------------------------------- ray casting
struct RaycastFixture
{
  pcl::SparseTSDFVolume::Ptr volume;
  std::unique_ptr<pcl::SurfaceRaycaster> caster;
};

using RaycastMethod = pcl::SurfaceRaycaster::Method;

const char*
methodName (RaycastMethod m)
{
  return m == RaycastMethod::EMBREE ? "embree" : "zbuffer";
}

const pcl::SparseTSDFVolume::Ptr&
fusedRedkitchen (float voxel)
{
  static std::map<float, pcl::SparseTSDFVolume::Ptr> volumes;
  auto it = volumes.find (voxel);
  if (it == volumes.end ())
    it = volumes.emplace (voxel, fuseRedkitchen (voxel)).first;
  return it->second;
}

const RaycastFixture&
raycastFixture (float voxel, RaycastMethod method = RaycastMethod::EMBREE)
{
  static std::map<std::pair<float, int>, RaycastFixture> fixtures;
  const std::pair<float, int> key (voxel, static_cast<int> (method));
  auto it = fixtures.find (key);
  if (it == fixtures.end ())
  {
    RaycastFixture f;
    f.volume = fusedRedkitchen (voxel);
    f.caster.reset (new pcl::SurfaceRaycaster);
    f.caster->setMethod (method);
    f.caster->setInputVolume (f.volume);
    f.caster->update ();
    it = fixtures.emplace (key, std::move (f)).first;
  }
  return it->second;
}

// Depth + map-frame normals of the middle frame's pose, 640 × 480 (the tracker's query).
void
BM_raycast (benchmark::State& state, float voxel, RaycastMethod method)
{
  if (!haveData (state))
    return;
  omp_set_num_threads (kThreads);
  const RaycastFixture& f = raycastFixture (voxel, method);
  const Eigen::Isometry3f pose = redkitchen ().poses[kFrames / 2];
  std::vector<float> depth, normals;
  for (auto _ : state)
  {
    f.caster->renderDepth (kKinect, pose, depth, &normals, nullptr, kMaxDepth);
    benchmark::DoNotOptimize (depth.data ());
  }
  state.SetLabel (methodName (method));
  state.counters["threads"] = kThreads;
  state.counters["hits"] = static_cast<double> (
    std::count_if (depth.begin (), depth.end (), [] (float d) { return std::isfinite (d); }));
  state.counters["triangles"] = static_cast<double> (f.caster->numTriangles ());
}

// What update() costs: from scratch (all blocks meshed and prepared: Embree builds its scene),
// and after integrating one more frame (only the changed blocks re-meshed and replaced).
void
BM_raycast_update (benchmark::State& state, float voxel, RaycastMethod method, bool incremental)
{
  if (!haveData (state))
    return;
  omp_set_num_threads (kThreads);
  const Sequence& seq = redkitchen ();
  // The fused volume itself (the frames integrated again; the render fixtures keep their meshes).
  const pcl::SparseTSDFVolume::Ptr& volume = fusedRedkitchen (voxel);
  pcl::SurfaceRaycaster caster;
  caster.setMethod (method);
  caster.setInputVolume (volume);
  if (incremental)
    caster.update ();
  std::size_t frame = 0, replaced = 0;
  for (auto _ : state)
  {
    if (incremental)
    {
      state.PauseTiming ();
      const std::size_t i = frame++ % seq.depth.size ();
      volume->setInputDepthImage (seq.depth[i].data.data (), 640, 480, 1000.f);
      volume->setSensorPose (seq.poses[i]);
      volume->integrate ();
      state.ResumeTiming ();
      replaced += caster.update ();
    }
    else
    {
      state.PauseTiming ();
      caster.setInputVolume (volume);
      state.ResumeTiming ();
      replaced += caster.update ();
    }
  }
  state.SetLabel (methodName (method));
  state.counters["threads"] = kThreads;
  state.counters["blocks_replaced"]
    = benchmark::Counter (static_cast<double> (replaced), benchmark::Counter::kAvgIterations);
  state.counters["triangles"] = static_cast<double> (caster.numTriangles ());
}

void
BM_raycast_image (benchmark::State& state, float voxel)
{
  if (!haveData (state))
    return;
  omp_set_num_threads (kThreads);
  const RaycastFixture& f = raycastFixture (voxel);
  const Eigen::Isometry3f pose = redkitchen ().poses[kFrames / 2];
  pcl::PointCloud<pcl::PointNormal> image;
  for (auto _ : state)
  {
    f.caster->render (kKinect, pose, image, nullptr, kMaxDepth);
    benchmark::DoNotOptimize (image.data ());
  }
}

void
BM_raycast_raymarch (benchmark::State& state, float voxel)
{
  if (!haveData (state))
    return;
  omp_set_num_threads (kThreads);
  const RaycastFixture& f = raycastFixture (voxel);
  const Eigen::Isometry3f pose = redkitchen ().poses[kFrames / 2];
  pcl::PointCloud<pcl::PointNormal> image;
  for (auto _ : state)
  {
    pcl::grasp_envelope::reference::raymarchTSDF (*f.volume, kKinect, pose, image, 0.1f, kMaxDepth);
    benchmark::DoNotOptimize (image.data ());
  }
  state.counters["hits"] = static_cast<double> (std::count_if (
    image.begin (), image.end (), [] (const pcl::PointNormal& p) { return std::isfinite (p.z); }));
}

// ------------------------------------------------------------------------- aisle memory
// A warehouse aisle 10 m long, 3 m wide and 2.5 m tall: shelf units 0.5 m deep on both sides
// (back panel, 5 boards, uprights every metre, boxes on the boards) and the floor between,
// seen by a camera driven along the aisle at two heights looking at both sides.
pcl::IndexedTriangleMesh
aisleMesh ()
{
  pcl::IndexedTriangleMesh scene;
  auto add = [&] (const Eigen::Vector3f& centre, const Eigen::Vector3f& size)
  {
    scene.append (pcl::grasp_envelope::mesh_primitives::box (size),
                  Eigen::Affine3f (Eigen::Translation3f (centre)));
  };
  add ({5.f, 0.f, -0.01f}, {10.f, 3.f, 0.02f}); // floor
  std::mt19937 rng (7);
  std::uniform_real_distribution<float> unit (0.f, 1.f);
  for (const float side : {-1.f, 1.f})
  {
    const float y_back = side * 1.49f, y_front = side * 1.0f, y_mid = 0.5f * (y_back + y_front);
    add ({5.f, y_back, 1.25f}, {10.f, 0.02f, 2.5f}); // back panel
    for (int b = 0; b < 5; ++b)                      // boards
      add ({5.f, y_mid, 0.1f + 0.55f * b}, {10.f, 0.5f, 0.02f});
    for (int u = 0; u <= 10; ++u) // uprights
      add ({static_cast<float> (u), y_mid, 1.25f}, {0.03f, 0.5f, 2.5f});
    for (int b = 0; b < 4; ++b) // goods
      for (float x = 0.05f; x < 9.8f;)
      {
        const Eigen::Vector3f size (0.1f + 0.3f * unit (rng), 0.1f + 0.3f * unit (rng),
                                    0.05f + 0.35f * unit (rng));
        if (unit (rng) < 0.8f)
          add ({x + 0.5f * size.x (), y_mid + side * 0.1f * unit (rng), 0.11f + 0.55f * b + 0.5f * size.z ()},
               size);
        x += size.x () + 0.02f + 0.1f * unit (rng);
      }
  }
  return scene;
}

std::vector<Eigen::Isometry3f>
aislePoses ()
{
  std::vector<Eigen::Isometry3f> poses;
  for (int i = 0; i <= 100; ++i)
    for (const float height : {0.8f, 1.8f})
      for (const float side : {-1.f, 1.f})
      {
        // Optical z towards the shelves (tilted 10° down), image y down.
        const Eigen::Vector3f eye (0.1f * i, 0.f, height);
        const Eigen::Vector3f z
          = Eigen::Vector3f (0.f, side * std::cos (0.17f), -std::sin (0.17f)).normalized ();
        const Eigen::Vector3f x = z.cross (Eigen::Vector3f::UnitZ ()).normalized () * -1.f;
        const Eigen::Vector3f y = z.cross (x);
        Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();
        pose.linear ().col (0) = x;
        pose.linear ().col (1) = y;
        pose.linear ().col (2) = z;
        pose.translation () = eye;
        poses.push_back (pose);
      }
  return poses;
}

void
BM_memory_aisle (benchmark::State& state, float voxel)
{
  omp_set_num_threads (kThreads);
  const pcl::IndexedTriangleMesh mesh = aisleMesh ();
  pcl::RaycastScene scene;
  scene.addMesh (mesh.vertices, mesh.triangles);
  scene.commit ();
  const auto poses = aislePoses ();
  const pcl::CameraIntrinsics k = pcl::CameraIntrinsics::primeSenseDefault ();
  for (auto _ : state)
  {
    pcl::SparseTSDFVolume::Parameters p = parameters (voxel);
    p.max_depth = 3.5f;
    pcl::SparseTSDFVolume volume (p);
    volume.setIntrinsics (k);
    std::vector<float> depth;
    std::size_t failed = 0;
    for (const auto& pose : poses)
    {
      scene.castCameraImages (k, pose, depth);
      volume.setInputDepthImage (depth.data (), k.width, k.height);
      volume.setSensorPose (pose);
      failed += !volume.integrate ();
    }
    if (failed)
      state.SkipWithError ("an aisle frame failed to integrate");
    const double bytes = static_cast<double> (volume.memoryUsage ());
    state.counters["frames"] = static_cast<double> (poses.size ());
    state.counters["MiB"] = bytes / (1024.0 * 1024.0);
    state.counters["blocks"] = static_cast<double> (volume.numBlocks ());
    state.counters["free_blocks"] = static_cast<double> (volume.numFreeBlocks ());
    state.counters["B_per_voxel"] = bytes / (volume.numBlocks () * double (pcl::TSDFBlock::kVoxels));
    state.counters["scene_m2"] = mesh.area ();
    state.counters["MiB_per_scene_m2"] = bytes / (1024.0 * 1024.0) / mesh.area ();
    const double dense_voxels = 10.0 * 3.0 * 2.5 / (double (voxel) * voxel * voxel);
    // A dense grid of the same 3-byte voxels (16-bit distance, 8-bit weight).
    state.counters["dense_GiB"] = dense_voxels * 3.0 / (1024.0 * 1024.0 * 1024.0);
    state.counters["block_B_per_voxel"] = sizeof (pcl::TSDFBlock) / double (pcl::TSDFBlock::kVoxels);
  }
}

} // namespace

BENCHMARK_CAPTURE (BM_integrate, 5mm, 0.005f)
  ->Name ("BM_integrate_5mm")
  ->Iterations (kFrames)
  ->UseManualTime ()
  ->Unit (benchmark::kMillisecond);
BENCHMARK_CAPTURE (BM_integrate, 10mm, 0.01f)
  ->Name ("BM_integrate_10mm")
  ->Iterations (kFrames)
  ->UseManualTime ()
  ->Unit (benchmark::kMillisecond);
#ifdef PCL_GE_HAVE_OPEN3D
BENCHMARK_CAPTURE (BM_integrate_open3d, scalable_5mm, 0.005f, Peer::SCALABLE)
  ->Name ("BM_integrate_open3d_scalable_5mm")
  ->Iterations (kFrames)
  ->UseManualTime ()
  ->Unit (benchmark::kMillisecond);
BENCHMARK_CAPTURE (BM_integrate_open3d, scalable_10mm, 0.01f, Peer::SCALABLE)
  ->Name ("BM_integrate_open3d_scalable_10mm")
  ->Iterations (kFrames)
  ->UseManualTime ()
  ->Unit (benchmark::kMillisecond);
BENCHMARK_CAPTURE (BM_integrate_open3d, vbg_5mm, 0.005f, Peer::VOXEL_BLOCK_GRID)
  ->Name ("BM_integrate_open3d_vbg_5mm")
  ->Iterations (kFrames)
  ->UseManualTime ()
  ->Unit (benchmark::kMillisecond);
BENCHMARK_CAPTURE (BM_integrate_open3d, vbg_10mm, 0.01f, Peer::VOXEL_BLOCK_GRID)
  ->Name ("BM_integrate_open3d_vbg_10mm")
  ->Iterations (kFrames)
  ->UseManualTime ()
  ->Unit (benchmark::kMillisecond);
BENCHMARK_CAPTURE (BM_integrate_open3d, uniform_5mm, 0.005f, Peer::UNIFORM)
  ->Name ("BM_integrate_open3d_uniform_5mm")
  ->Iterations (kFrames)
  ->UseManualTime ()
  ->Unit (benchmark::kMillisecond);
BENCHMARK_CAPTURE (BM_integrate_open3d, uniform_10mm, 0.01f, Peer::UNIFORM)
  ->Name ("BM_integrate_open3d_uniform_10mm")
  ->Iterations (kFrames)
  ->UseManualTime ()
  ->Unit (benchmark::kMillisecond);
#endif
BENCHMARK_CAPTURE (BM_raycast, 5mm, 0.005f, RaycastMethod::EMBREE)
  ->Name ("BM_raycast_embree_5mm")
  ->Unit (benchmark::kMillisecond)
  ->UseRealTime ();
BENCHMARK_CAPTURE (BM_raycast, zbuffer_5mm, 0.005f, RaycastMethod::ZBUFFER)
  ->Name ("BM_raycast_zbuffer_5mm")
  ->Unit (benchmark::kMillisecond)
  ->UseRealTime ();
BENCHMARK_CAPTURE (BM_raycast, 10mm, 0.01f, RaycastMethod::EMBREE)
  ->Name ("BM_raycast_embree_10mm")
  ->Unit (benchmark::kMillisecond)
  ->UseRealTime ();
BENCHMARK_CAPTURE (BM_raycast, zbuffer_10mm, 0.01f, RaycastMethod::ZBUFFER)
  ->Name ("BM_raycast_zbuffer_10mm")
  ->Unit (benchmark::kMillisecond)
  ->UseRealTime ();
BENCHMARK_CAPTURE (BM_raycast_update, embree_full_5mm, 0.005f, RaycastMethod::EMBREE, false)
  ->Name ("BM_raycast_update_full_embree_5mm")
  ->Iterations (3)
  ->Unit (benchmark::kMillisecond)
  ->UseRealTime ();
BENCHMARK_CAPTURE (BM_raycast_update, zbuffer_full_5mm, 0.005f, RaycastMethod::ZBUFFER, false)
  ->Name ("BM_raycast_update_full_zbuffer_5mm")
  ->Iterations (3)
  ->Unit (benchmark::kMillisecond)
  ->UseRealTime ();
BENCHMARK_CAPTURE (BM_raycast_update, embree_frame_5mm, 0.005f, RaycastMethod::EMBREE, true)
  ->Name ("BM_raycast_update_frame_embree_5mm")
  ->Iterations (10)
  ->Unit (benchmark::kMillisecond)
  ->UseRealTime ();
BENCHMARK_CAPTURE (BM_raycast_update, zbuffer_frame_5mm, 0.005f, RaycastMethod::ZBUFFER, true)
  ->Name ("BM_raycast_update_frame_zbuffer_5mm")
  ->Iterations (10)
  ->Unit (benchmark::kMillisecond)
  ->UseRealTime ();
BENCHMARK_CAPTURE (BM_raycast_image, 5mm, 0.005f)
  ->Name ("BM_raycast_embree_organized_5mm")
  ->Unit (benchmark::kMillisecond)
  ->UseRealTime ();
BENCHMARK_CAPTURE (BM_raycast_raymarch, 5mm, 0.005f)
  ->Name ("BM_raycast_raymarch_5mm")
  ->Unit (benchmark::kMillisecond)
  ->UseRealTime ();
BENCHMARK_CAPTURE (BM_raycast_raymarch, 10mm, 0.01f)
  ->Name ("BM_raycast_raymarch_10mm")
  ->Unit (benchmark::kMillisecond)
  ->UseRealTime ();
BENCHMARK_CAPTURE (BM_memory_aisle, 5mm, 0.005f)
  ->Name ("BM_memory_aisle_5mm")
  ->Iterations (1)
  ->Unit (benchmark::kMillisecond)
  ->UseRealTime ();

namespace
{

// Per voxel size: the median over repetitions of each integration row's median_ms, and how many
// times faster ours is than each peer (peer / ours).
void
printIntegrationSummary ()
{
  const auto& m = integrationMedians ();
  if (m.empty ())
    return;
  std::cout << "\nintegration summary (" << kThreads
            << " threads; median over repetitions of the per-frame median, ms; x: peer / ours)\n";
  for (const std::string size : {"5mm ", "10mm "})
  {
    const auto ours = m.find (size + "ours");
    for (const auto& [row, v] : m)
    {
      if (row.rfind (size, 0) != 0)
        continue;
      const double t = medianOf (v);
      std::cout << "  " << row << ": " << t << " ms";
      if (ours != m.end () && row != ours->first && medianOf (ours->second) > 0.0)
        std::cout << "  (ours " << t / medianOf (ours->second) << "x faster)";
      std::cout << "\n";
    }
  }
}

} // namespace

int
main (int argc, char** argv)
{
  // Open3D reads OMP_NUM_THREADS once, when the OpenMP runtime starts (before main):
  // re-execute with it set so that the peers run on the same threads as ours.
  const std::string threads = std::to_string (kThreads);
  const char* omp = std::getenv ("OMP_NUM_THREADS");
  if (!omp || threads != omp)
  {
    setenv ("OMP_NUM_THREADS", threads.c_str (), 1);
    execv ("/proc/self/exe", argv);
    std::cerr << "bench_tsdf: cannot re-execute itself with OMP_NUM_THREADS=" << threads << ": "
              << std::strerror (errno) << "\n";
    return 1;
  }
  pcl::console::setVerbosityLevel (pcl::console::L_ERROR);
  benchmark::Initialize (&argc, argv);
  if (benchmark::ReportUnrecognizedArguments (argc, argv))
    return 1;
  benchmark::AddCustomContext ("threads (ours and peers, OMP_NUM_THREADS)", threads);
  benchmark::RunSpecifiedBenchmarks ();
  benchmark::Shutdown ();
  printIntegrationSummary ();
  return 0;
}
