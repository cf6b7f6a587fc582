// CollisionMapPrecompute / CollisionMap (Sec. III-B) on the paper's 15 × 100 × 7 grids:
// precompute time, map size (memory, file) and load time, for the cylinder and the sphere
// primitive, both gripper presets, at 5 mm and 10 mm. Goal: ≤ 64 MB in memory and on
// disk at 5 mm, loading in well under a second. The MaxVolumeBox search on 15 × 100 × 7 grids
// is in bench_max_volume_box.cpp.
//
// Counters: memory_MB (tables in memory), file_MB (the .gecm file), entries (posture-step
// pairs listed), naive_MB (what a cell → (sample, part, q-interval) list of the full 10 500
// samples would hold at 8 bytes per entry: entries × n_alpha × 8, for scale).
#include <pcl_grasp_envelope/envelope/collision_map.h>

#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <tuple>

namespace
{

pcl::GraspEnvelopePrimitive
primitiveOf (int sphere)
{
  return sphere ? pcl::GraspEnvelopePrimitive::sphere () : pcl::GraspEnvelopePrimitive::cylinder ();
}

pcl::GripperModel
gripperOf (int parallel_jaw)
{
  return parallel_jaw ? pcl::GripperModel::parallelJaw () : pcl::GripperModel::velvetFingers ();
}

float
resolutionOf (int millimetres)
{
  return static_cast<float> (millimetres) * 1e-3f;
}

std::string
mapPath (int sphere, int parallel_jaw, int millimetres)
{
  return (std::filesystem::temp_directory_path ()
          / ("bench_collision_map_" + std::string (sphere ? "sphere" : "cylinder") + "_"
             + (parallel_jaw ? "parallel_jaw" : "velvet_fingers") + "_" + std::to_string (millimetres)
             + "mm.gecm"))
    .string ();
}

void
setSizeCounters (benchmark::State& state, const pcl::CollisionMap& map, const std::string& path)
{
  state.counters["memory_MB"] = static_cast<double> (map.getMemoryBytes ()) / (1024.0 * 1024.0);
  state.counters["entries"] = static_cast<double> (map.getEntryCount ());
  state.counters["naive_MB"]
    = static_cast<double> (map.getEntryCount ()) * map.getStepCount () * 8.0 / (1024.0 * 1024.0);
  state.counters["keys"] = static_cast<double> (map.getKeyCount ());
  if (!path.empty () && std::filesystem::exists (path))
    state.counters["file_MB"] = static_cast<double> (std::filesystem::file_size (path)) / (1024.0 * 1024.0);
}

// Args: sphere (0/1), parallel_jaw (0/1), resolution in mm, threads.
void
BM_CollisionMap_Precompute (benchmark::State& state)
{
  const int sphere = static_cast<int> (state.range (0));
  const int jaw = static_cast<int> (state.range (1));
  const int mm = static_cast<int> (state.range (2));
  pcl::CollisionMapPrecompute pre;
  pre.setGripper (gripperOf (jaw));
  pre.setPrimitive (primitiveOf (sphere));
  pre.setResolution (resolutionOf (mm));
  pre.setNumberOfThreads (static_cast<int> (state.range (3)));
  pcl::CollisionMap map;
  for (auto _ : state)
  {
    if (!pre.compute (map))
    {
      state.SkipWithError ("precompute failed");
      return;
    }
    benchmark::DoNotOptimize (map.getKeyCount ());
  }
  const std::string path = mapPath (sphere, jaw, mm);
  if (!map.save (path))
  {
    state.SkipWithError ("cannot write the map");
    return;
  }
  setSizeCounters (state, map, path);
}

// Loads the file written by the precompute benchmark of the same arguments (run that first:
// the registration order below does), with full validation (magic, version, header, CRC-32,
// table consistency) and the compatibility check.
void
BM_CollisionMap_Load (benchmark::State& state)
{
  const int sphere = static_cast<int> (state.range (0));
  const int jaw = static_cast<int> (state.range (1));
  const int mm = static_cast<int> (state.range (2));
  const std::string path = mapPath (sphere, jaw, mm);
  const pcl::GripperModel gripper = gripperOf (jaw);
  const pcl::GraspEnvelopePrimitive primitive = primitiveOf (sphere);
  if (!std::filesystem::exists (path))
  {
    state.SkipWithError ("no map file (run the precompute benchmark first)");
    return;
  }
  pcl::CollisionMap map;
  for (auto _ : state)
  {
    if (!map.load (path, gripper, primitive, resolutionOf (mm)))
    {
      state.SkipWithError (map.getLastError ().c_str ());
      return;
    }
    benchmark::DoNotOptimize (map.getKeyCount ());
  }
  setSizeCounters (state, map, path);
}

void
precomputeArgs (benchmark::internal::Benchmark* b)
{
  b->ArgNames ({"sphere", "parallel_jaw", "mm"});
  for (int mm : {10, 5})
    for (int sphere : {0, 1})
      for (int jaw : {0, 1})
        b->Args ({sphere, jaw, mm});
}

// The precomputation also on 1 and 2 threads (the map is the same).
void
precomputeThreadArgs (benchmark::internal::Benchmark* b)
{
  b->ArgNames ({"sphere", "parallel_jaw", "mm", "threads"});
  for (int mm : {10, 5})
    for (int sphere : {0, 1})
      for (int jaw : {0, 1})
        for (int threads : {1, 2})
          b->Args ({sphere, jaw, mm, threads});
}

} // namespace

BENCHMARK (BM_CollisionMap_Precompute)
  ->Apply (precomputeThreadArgs)
  ->Unit (benchmark::kMillisecond)
  ->Iterations (1);
BENCHMARK (BM_CollisionMap_Load)->Apply (precomputeArgs)->Unit (benchmark::kMillisecond);

BENCHMARK_MAIN ();
