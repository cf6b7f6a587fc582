// Grasp envelope benchmarks. Extraction (paper Sec. III-C/D): occupancy source (the scene
// voxelized at the map resolution) + primitive pose + loaded collision map -> envelopes, one
// thread, on a cluttered shelf-like scene and on a real mOSD scan; the voxelization is
// measured on its own (BM_extract_voxelization_*).
#include <pcl_grasp_envelope/collision_map.h>
#include <pcl_grasp_envelope/grasp_envelope_estimation.h>
#include <pcl_grasp_envelope/point_cloud_occupancy_source.h>
#include <pcl_grasp_envelope/target_primitive_fitting.h>

#include "common/cluttered_scene.h"

#include <pcl/ModelCoefficients.h>
#include <pcl/PointIndices.h>
#include <pcl/io/pcd_io.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <benchmark/benchmark.h>

#include <filesystem>
#include <map>
#include <memory>
#include <string>

namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZL>;

// The paper's grid (15 x 100 x 7 cylinder) for the velvet_fingers gripper; built once per resolution.
pcl::CollisionMap::ConstPtr
paperMap (float resolution)
{
  static std::map<float, pcl::CollisionMap::ConstPtr> maps;
  auto& m = maps[resolution];
  if (!m)
  {
    pcl::CollisionMapPrecompute pre;
    pre.setGripper (pcl::GripperModel::velvetFingers ());
    pre.setPrimitive (pcl::GraspEnvelopePrimitive::cylinder ());
    pre.setResolution (resolution);
    auto map = std::make_shared<pcl::CollisionMap> ();
    if (!pre.compute (*map))
      return nullptr;
    m = map;
  }
  return m;
}

struct Scene
{
  Cloud::ConstPtr cloud;
  std::uint32_t label = 0;
  std::uint32_t divisor = 1;
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();
  std::string error;
};

const Scene&
shelfScene ()
{
  static const Scene scene = [] {
    Scene s;
    const auto shelf = pcl_ge_test::makeClutteredShelf (7, 8);
    s.cloud = shelf.cloud;
    s.label = pcl_ge_test::kTarget;
    s.pose = shelf.primitive_pose;
    return s;
  }();
  return scene;
}

// mOSD learn33 (cans, bowls, mugs): object 2 (labels 20..29) as the target; primitive at its
// centroid, axis along the table normal (towards the camera side), as pcl_ge_extract does.
const Scene&
scanScene ()
{
  static const Scene scene = [] {
    Scene s;
    const std::string path = std::string (PCL_GE_TEST_DATA) + "/mosd_tabletop/learn33.pcd";
    auto cloud = std::make_shared<Cloud> ();
    if (!std::filesystem::exists (path) || pcl::io::loadPCDFile (path, *cloud) < 0)
    {
      s.error = "cannot read " + path;
      return s;
    }
    s.cloud = cloud;
    s.label = 2;
    s.divisor = 10;
    auto finite = std::make_shared<Cloud> ();
    Eigen::Vector3d sum = Eigen::Vector3d::Zero ();
    std::size_t n = 0;
    for (const auto& p : *cloud)
      if (std::isfinite (p.x))
      {
        finite->push_back (p);
        if (p.label / 10 == 2)
        {
          sum += p.getVector3fMap ().cast<double> ();
          ++n;
        }
      }
    pcl::SACSegmentation<pcl::PointXYZL> seg;
    seg.setModelType (pcl::SACMODEL_PLANE);
    seg.setMethodType (pcl::SAC_RANSAC);
    seg.setDistanceThreshold (0.01);
    seg.setOptimizeCoefficients (true);
    seg.setInputCloud (finite);
    pcl::ModelCoefficients coeff;
    pcl::PointIndices inliers;
    seg.segment (inliers, coeff);
    if (n == 0 || coeff.values.size () != 4)
    {
      s.error = "no target or no plane in " + path;
      return s;
    }
    Eigen::Vector3f normal (coeff.values[0], coeff.values[1], coeff.values[2]);
    if (coeff.values[3] < 0.f)  // camera at the origin on the positive side
      normal = -normal;
    s.pose = pcl::makePrimitivePose ((sum / double (n)).cast<float> (), normal.normalized ());
    return s;
  }();
  return scene;
}

void
extract (benchmark::State& state, const Scene& scene, float resolution)
{
  if (!scene.error.empty ())
  {
    state.SkipWithError (scene.error.c_str ());
    return;
  }
  const auto map = paperMap (resolution);
  if (!map)
  {
    state.SkipWithError ("collision map precomputation failed");
    return;
  }
  auto source = std::make_shared<pcl::PointCloudOccupancySource<pcl::PointXYZL>> ();
  source->setInputCloud (scene.cloud);
  source->setTargetLabel (scene.label, scene.divisor);
  if (!source->prepare (resolution))
  {
    state.SkipWithError ("voxelization failed");
    return;
  }
  pcl::GraspEnvelopePrimitive primitive = map->getPrimitive ();
  primitive.setPose (scene.pose);
  pcl::GraspEnvelopeEstimation<pcl::PointXYZL> est;
  est.setOccupancySource (source);
  est.setPrimitive (primitive);
  est.setCollisionMap (map);
  est.setMaxEnvelopes (3);
  std::vector<pcl::GraspEnvelope> envelopes;
  double collision = 0.0, box = 0.0, cells = 0.0;
  for (auto _ : state)
  {
    if (!est.compute (envelopes))
    {
      state.SkipWithError (est.getReason ().c_str ());
      return;
    }
    benchmark::DoNotOptimize (envelopes.data ());
    collision += est.getTiming ().collision_ms;
    box += est.getTiming ().box_search_ms;
    cells += est.getTiming ().cells_ms;
  }
  const double it = static_cast<double> (state.iterations ());
  state.counters["cells_ms"] = cells / it;
  state.counters["collision_ms"] = collision / it;
  state.counters["box_search_ms"] = box / it;
  state.counters["cells_in_reach"] = static_cast<double> (est.getTiming ().pass.cells_in_reach);
  state.counters["runs_visited"] = static_cast<double> (est.getTiming ().pass.runs_visited);
  state.counters["valid"] = static_cast<double> (est.getValidCount ());
  state.counters["best_Q"] = envelopes.empty () ? 0.0 : static_cast<double> (envelopes.front ().quality);
}

void
voxelize (benchmark::State& state, const Scene& scene, float resolution)
{
  if (!scene.error.empty ())
  {
    state.SkipWithError (scene.error.c_str ());
    return;
  }
  pcl::PointCloudOccupancySource<pcl::PointXYZL> source;
  source.setInputCloud (scene.cloud);
  source.setTargetLabel (scene.label, scene.divisor);
  for (auto _ : state)
  {
    if (!source.prepare (resolution))
    {
      state.SkipWithError ("voxelization failed");
      return;
    }
    benchmark::DoNotOptimize (source.getCachedCellCount ());
  }
  state.counters["points"] = static_cast<double> (scene.cloud->size ());
  state.counters["cells"] = static_cast<double> (source.getCachedCellCount ());
}

void BM_extract_shelf_10mm (benchmark::State& s) { extract (s, shelfScene (), 0.01f); }
void BM_extract_shelf_5mm (benchmark::State& s) { extract (s, shelfScene (), 0.005f); }
void BM_extract_mosd_learn33_10mm (benchmark::State& s) { extract (s, scanScene (), 0.01f); }
void BM_extract_mosd_learn33_5mm (benchmark::State& s) { extract (s, scanScene (), 0.005f); }
void BM_extract_voxelization_shelf_10mm (benchmark::State& s) { voxelize (s, shelfScene (), 0.01f); }
void BM_extract_voxelization_shelf_5mm (benchmark::State& s) { voxelize (s, shelfScene (), 0.005f); }
void BM_extract_voxelization_mosd_learn33_10mm (benchmark::State& s) { voxelize (s, scanScene (), 0.01f); }
void BM_extract_voxelization_mosd_learn33_5mm (benchmark::State& s) { voxelize (s, scanScene (), 0.005f); }

} // namespace

BENCHMARK (BM_extract_shelf_10mm)->Unit (benchmark::kMillisecond);
BENCHMARK (BM_extract_shelf_5mm)->Unit (benchmark::kMillisecond);
BENCHMARK (BM_extract_mosd_learn33_10mm)->Unit (benchmark::kMillisecond);
BENCHMARK (BM_extract_mosd_learn33_5mm)->Unit (benchmark::kMillisecond);
BENCHMARK (BM_extract_voxelization_shelf_10mm)->Unit (benchmark::kMillisecond);
BENCHMARK (BM_extract_voxelization_shelf_5mm)->Unit (benchmark::kMillisecond);
BENCHMARK (BM_extract_voxelization_mosd_learn33_10mm)->Unit (benchmark::kMillisecond);
BENCHMARK (BM_extract_voxelization_mosd_learn33_5mm)->Unit (benchmark::kMillisecond);

BENCHMARK_MAIN ();
