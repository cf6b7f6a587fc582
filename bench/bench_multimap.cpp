// MultiTSDFMap: integration time per 640 × 480 frame with 1,
// 5 and 20 object instances on a shelf board, against a single SparseTSDFVolume at the fine
// resolution (5 mm) over the whole scene; the memory of both is reported as counters
// (bytes after fusing the views). Scenes: a 0.9 m × 0.45 m board with a back wall and N
// cylinders in a grid, rendered with Embree (RaycastScene) from 3 front cameras at 0.8 m,
// labels = instance ids.
// Envelope extraction (GraspEnvelopeEstimation, collision pass + box search) on the
// multi-map (target instance at 5 mm, background at 10 mm) against a single 5 mm TSDF whose
// target cells are marked by the labelled target points (TargetMarkingOccupancySource), same
// primitive (fitted to the target instance), same 5 mm collision map; counters: Q of the
// best envelope and the number of valid samples, for both unknown-space policies.
#include <pcl_grasp_envelope/envelope/collision_map.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_estimation.h>
#include <pcl_grasp_envelope/envelope/point_cloud_occupancy_source.h>
#include <pcl_grasp_envelope/pipeline/instance_primitive_fitting.h>
#include <pcl_grasp_envelope/raycast/raycast_scene.h>
#include <pcl_grasp_envelope/simulation/indexed_triangle_mesh.h>
#include <pcl_grasp_envelope/simulation/scene_simulator.h>
#include <pcl_grasp_envelope/tsdf/multi_tsdf_map.h>
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>

#include <benchmark/benchmark.h>

#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace
{

const pcl::CameraIntrinsics kCamera = pcl::CameraIntrinsics::primeSenseDefault ();

struct BenchScene
{
  std::vector<pcl::PointCloud<pcl::PointXYZL>::Ptr> clouds;
  std::vector<Eigen::Isometry3f> poses;
};

/** Board (top at z = 0), back wall, and \a n cylinders in a grid on the board, seen from 3
 * front views; 1 mm Gaussian depth noise. */
const BenchScene&
scene (int n)
{
  static std::map<int, BenchScene> cache;
  auto it = cache.find (n);
  if (it != cache.end ())
    return it->second;
  pcl::RaycastScene raycast;
  const pcl::IndexedTriangleMesh board = pcl::grasp_envelope::mesh_primitives::box ({0.9f, 0.45f, 0.02f});
  pcl::IndexedTriangleMesh placed = board;
  placed.transform (Eigen::Affine3f (Eigen::Translation3f (0.f, 0.f, -0.01f)));
  raycast.addMesh (placed.vertices, placed.triangles, 0);
  pcl::IndexedTriangleMesh wall = pcl::grasp_envelope::mesh_primitives::box ({0.9f, 0.02f, 0.4f});
  wall.transform (Eigen::Affine3f (Eigen::Translation3f (0.f, 0.235f, 0.2f)));
  raycast.addMesh (wall.vertices, wall.triangles, 0);
  // A grid of up to 5 columns × 4 rows, 0.16 m × 0.09 m apart, staggered so rows show.
  const int columns = std::min (n, 5);
  for (int i = 0; i < n; ++i)
  {
    const int row = i / 5, col = i % 5;
    const float x = (col - 0.5f * (columns - 1)) * 0.16f + (row % 2) * 0.04f;
    const float y = -0.15f + row * 0.09f;
    const float h = 0.08f + 0.03f * row + 0.01f * (i % 3);
    pcl::IndexedTriangleMesh c
      = pcl::grasp_envelope::mesh_primitives::cylinder (0.025f + 0.002f * (i % 4), h, 64);
    c.transform (Eigen::Affine3f (Eigen::Translation3f (x, y, 0.f)));
    raycast.addMesh (c.vertices, c.triangles, static_cast<std::uint32_t> (i + 1));
  }
  raycast.commit ();
  BenchScene& s = cache[n];
  std::mt19937 rng (n);
  std::normal_distribution<float> noise (0.f, 0.001f);
  const float nan = std::numeric_limits<float>::quiet_NaN ();
  for (const float a : {-0.4f, 0.f, 0.4f})
  {
    const Eigen::Vector3f target (0.f, 0.f, 0.06f);
    const Eigen::Vector3f eye = target + Eigen::Vector3f (0.8f * std::sin (a), -0.8f * std::cos (a), 0.4f);
    const Eigen::Isometry3f pose = pcl::lookAtCameraPose (eye, target);
    std::vector<pcl::RaycastScene::Hit> hits;
    raycast.castCamera (kCamera, pose, hits);
    pcl::PointCloud<pcl::PointXYZL>::Ptr cloud (
      new pcl::PointCloud<pcl::PointXYZL> (kCamera.width, kCamera.height));
    for (int v = 0; v < kCamera.height; ++v)
      for (int u = 0; u < kCamera.width; ++u)
      {
        const pcl::RaycastScene::Hit& h = hits[static_cast<std::size_t> (v) * kCamera.width + u];
        pcl::PointXYZL& p = cloud->at (u, v);
        p.label = h.hit () ? h.user_id : 0;
        if (!h.hit ())
        {
          p.x = p.y = p.z = nan;
          continue;
        }
        p.getVector3fMap ()
          = kCamera.backProject (static_cast<float> (u), static_cast<float> (v), h.t + noise (rng));
      }
    s.clouds.push_back (cloud);
    s.poses.push_back (pose);
  }
  return s;
}

pcl::MultiTSDFMapParameters
multiParameters ()
{
  pcl::MultiTSDFMapParameters p; // background 10 mm (trunc 4 cm), instances 5 mm (trunc 2 cm)
  return p;
}

pcl::SparseTSDFVolumeParameters
fineParameters ()
{
  return pcl::MultiTSDFMapParameters::makeVolume (0.005f, 0.02f);
}

void
fuse (pcl::MultiTSDFMap& map, const BenchScene& s, std::size_t frame)
{
  map.setInputCloud<pcl::PointXYZL> (s.clouds[frame]);
  map.setIntrinsics (kCamera);
  map.setSensorPose (s.poses[frame]);
  if (!map.integrate ())
    throw std::runtime_error ("MultiTSDFMap::integrate failed");
}

void
fuse (pcl::SparseTSDFVolume& volume, const BenchScene& s, std::size_t frame)
{
  volume.setInputCloud<pcl::PointXYZL> (s.clouds[frame]);
  volume.setIntrinsics (kCamera);
  volume.setSensorPose (s.poses[frame]);
  if (!volume.integrate ())
    throw std::runtime_error ("SparseTSDFVolume::integrate failed");
}

// Time per frame: each iteration integrates the next of the 3 views into a map that already
// holds the others (steady state after the first pass); memory after all 3 views.
void
BM_MultiTSDFMap_Integrate (benchmark::State& state)
{
  const BenchScene& s = scene (static_cast<int> (state.range (0)));
  pcl::MultiTSDFMap map (multiParameters ());
  for (std::size_t f = 0; f < s.clouds.size (); ++f)
    fuse (map, s, f);
  std::size_t frame = 0;
  for (auto _ : state)
  {
    fuse (map, s, frame);
    frame = (frame + 1) % s.clouds.size ();
  }
  state.counters["instances"] = static_cast<double> (map.numInstances ());
  state.counters["memory_MB"] = static_cast<double> (map.memoryUsage ()) / 1e6;
}

void
BM_SingleFineTSDF_Integrate (benchmark::State& state)
{
  const BenchScene& s = scene (static_cast<int> (state.range (0)));
  pcl::SparseTSDFVolume volume (fineParameters ());
  for (std::size_t f = 0; f < s.clouds.size (); ++f)
    fuse (volume, s, f);
  std::size_t frame = 0;
  for (auto _ : state)
  {
    fuse (volume, s, frame);
    frame = (frame + 1) % s.clouds.size ();
  }
  state.counters["memory_MB"] = static_cast<double> (volume.memoryUsage ()) / 1e6;
}

// First-pass cost: a fresh map and all 3 views (allocation included).
void
BM_MultiTSDFMap_FuseFresh3Views (benchmark::State& state)
{
  const BenchScene& s = scene (static_cast<int> (state.range (0)));
  for (auto _ : state)
  {
    pcl::MultiTSDFMap map (multiParameters ());
    for (std::size_t f = 0; f < s.clouds.size (); ++f)
      fuse (map, s, f);
    benchmark::DoNotOptimize (map.numInstances ());
  }
}

void
BM_SingleFineTSDF_FuseFresh3Views (benchmark::State& state)
{
  const BenchScene& s = scene (static_cast<int> (state.range (0)));
  for (auto _ : state)
  {
    pcl::SparseTSDFVolume volume (fineParameters ());
    for (std::size_t f = 0; f < s.clouds.size (); ++f)
      fuse (volume, s, f);
    benchmark::DoNotOptimize (volume.numBlocks ());
  }
}

// Per-frame association cost in the per-frame segment mode (Embree label rendering of the
// current maps into the view + overlap), on top of the integration.
void
BM_MultiTSDFMap_IntegratePerFrameSegments (benchmark::State& state)
{
  const BenchScene& s = scene (static_cast<int> (state.range (0)));
  pcl::MultiTSDFMapParameters p = multiParameters ();
  p.label_mode = pcl::InstanceLabelMode::PER_FRAME_SEGMENTS;
  pcl::MultiTSDFMap map (p);
  for (std::size_t f = 0; f < s.clouds.size (); ++f)
    fuse (map, s, f);
  std::size_t frame = 0;
  for (auto _ : state)
  {
    fuse (map, s, frame);
    frame = (frame + 1) % s.clouds.size ();
  }
  state.counters["instances"] = static_cast<double> (map.numInstances ());
}

struct EnvelopeSetup
{
  std::shared_ptr<pcl::MultiTSDFMap> multi;
  std::shared_ptr<pcl::SparseTSDFVolume> single;
  std::shared_ptr<pcl::TargetMarkingOccupancySource> single_marked;
  pcl::GraspEnvelopePrimitive primitive;
  pcl::CollisionMap::ConstPtr collision_map;
};

constexpr std::uint32_t kEnvelopeTarget = 3; // middle cylinder of the front row

const EnvelopeSetup&
envelopeSetup ()
{
  static std::unique_ptr<EnvelopeSetup> setup;
  if (setup)
    return *setup;
  setup = std::make_unique<EnvelopeSetup> ();
  const BenchScene& s = scene (5);
  setup->multi = std::make_shared<pcl::MultiTSDFMap> (multiParameters ());
  setup->single = std::make_shared<pcl::SparseTSDFVolume> (fineParameters ());
  std::vector<Eigen::Vector3f> target_points;
  for (std::size_t f = 0; f < s.clouds.size (); ++f)
  {
    fuse (*setup->multi, s, f);
    fuse (*setup->single, s, f);
    for (const auto& p : *s.clouds[f])
      if (p.label == kEnvelopeTarget && std::isfinite (p.z))
        target_points.push_back (s.poses[f] * p.getVector3fMap ());
  }
  setup->single_marked = std::make_shared<pcl::TargetMarkingOccupancySource> (setup->single);
  setup->single_marked->setTargetPoints (target_points);
  if (!setup->multi->setTargetInstance (kEnvelopeTarget))
    throw std::runtime_error ("no target instance");
  pcl::TargetPrimitive fitted;
  std::string why;
  if (!pcl::fitInstancePrimitive (*setup->multi, kEnvelopeTarget, fitted, &why))
    throw std::runtime_error ("fit failed: " + why);
  setup->primitive = pcl::GraspEnvelopePrimitive::cylinder (0.1f, 0.25f, 8, 60, -0.04f, 0.04f, 5);
  setup->primitive.setPose (fitted.pose);
  pcl::CollisionMapPrecompute pre;
  pre.setGripper (pcl::GripperModel::velvetFingers ());
  pre.setPrimitive (setup->primitive);
  pre.setResolution (0.005f);
  auto map = std::make_shared<pcl::CollisionMap> ();
  if (!pre.compute (*map))
    throw std::runtime_error ("collision map precompute failed");
  setup->collision_map = map;
  return *setup;
}

void
runEnvelope (benchmark::State& state, const pcl::OccupancySource::ConstPtr& source)
{
  const EnvelopeSetup& setup = envelopeSetup ();
  const bool unknown_occupied = state.range (0) != 0;
  pcl::GraspEnvelopeEstimation<pcl::PointXYZ> est;
  est.setOccupancySource (source);
  est.setPrimitive (setup.primitive);
  est.setCollisionMap (setup.collision_map);
  est.setUnknownPolicy (unknown_occupied, false);
  std::vector<pcl::GraspEnvelope> envelopes;
  for (auto _ : state)
  {
    if (!est.compute (envelopes))
      throw std::runtime_error ("estimation failed: " + est.getLastError ());
  }
  state.counters["Q"] = envelopes.empty () ? 0.0 : static_cast<double> (envelopes[0].quality);
  state.counters["valid"] = static_cast<double> (est.getValidCount ());
  state.counters["cells"] = static_cast<double> (est.getTiming ().pass.cells);
}

// Arg: 1 = unknown space occupied for the palm (default policy), 0 = unknown free.
void
BM_Envelope_MultiTSDFMap (benchmark::State& state)
{
  runEnvelope (state, envelopeSetup ().multi);
}

void
BM_Envelope_SingleFineTSDF (benchmark::State& state)
{
  runEnvelope (state, envelopeSetup ().single_marked);
}

} // namespace

BENCHMARK (BM_Envelope_MultiTSDFMap)->Arg (1)->Arg (0)->Unit (benchmark::kMillisecond);
BENCHMARK (BM_Envelope_SingleFineTSDF)->Arg (1)->Arg (0)->Unit (benchmark::kMillisecond);
BENCHMARK (BM_MultiTSDFMap_Integrate)->Arg (1)->Arg (5)->Arg (20)->Unit (benchmark::kMillisecond);
BENCHMARK (BM_SingleFineTSDF_Integrate)->Arg (1)->Arg (5)->Arg (20)->Unit (benchmark::kMillisecond);
BENCHMARK (BM_MultiTSDFMap_IntegratePerFrameSegments)
  ->Arg (1)
  ->Arg (5)
  ->Arg (20)
  ->Unit (benchmark::kMillisecond);
BENCHMARK (BM_MultiTSDFMap_FuseFresh3Views)->Arg (1)->Arg (5)->Arg (20)->Unit (benchmark::kMillisecond);
BENCHMARK (BM_SingleFineTSDF_FuseFresh3Views)->Arg (1)->Arg (5)->Arg (20)->Unit (benchmark::kMillisecond);

BENCHMARK_MAIN ();
