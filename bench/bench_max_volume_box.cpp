// MaxVolumeBox (Sec. III-D) on the paper's 15 × 100 × 7 grid (α wraps): time per search,
// top-1 and top-5, at several densities of valid samples. Two kinds of masks: independent
// random cells (few large boxes), and clustered masks (valid blobs as after a collision pass).
#include <pcl_grasp_envelope/envelope/max_volume_box.h>

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace
{

const std::array<int, 3> kDims{15, 100, 7};
const std::array<bool, 3> kWrap{false, true, false};

std::vector<std::uint8_t>
randomMask (double density, unsigned seed)
{
  std::mt19937 rng (seed);
  std::uniform_real_distribution<double> u (0.0, 1.0);
  std::vector<std::uint8_t> mask (10500);
  for (auto& m : mask)
    m = u (rng) < density;
  return mask;
}

// Valid where a smooth random field is below a threshold chosen to hit the density: blobs of
// valid samples, the shape a cluttered scene leaves.
std::vector<std::uint8_t>
clusteredMask (double density, unsigned seed)
{
  std::mt19937 rng (seed);
  std::uniform_real_distribution<double> u (0.0, 1.0);
  std::vector<double> field (10500, 0.0);
  for (int blob = 0; blob < 12; ++blob)
  {
    const double ci = u (rng) * 15, cj = u (rng) * 100, ck = u (rng) * 7;
    for (int i = 0; i < 15; ++i)
      for (int j = 0; j < 100; ++j)
        for (int k = 0; k < 7; ++k)
        {
          double dj = std::abs (j - cj);
          dj = std::min (dj, 100 - dj);
          const double r2 = (i - ci) * (i - ci) / 16.0 + dj * dj / 100.0 + (k - ck) * (k - ck) / 4.0;
          field[(i * 100 + j) * 7 + k] += std::exp (-r2);
        }
  }
  std::vector<double> sorted = field;
  const std::size_t cut = static_cast<std::size_t> ((1.0 - density) * (sorted.size () - 1));
  std::nth_element (sorted.begin (), sorted.begin () + cut, sorted.end ());
  const double threshold = sorted[cut];
  std::vector<std::uint8_t> mask (10500);
  for (std::size_t n = 0; n < mask.size (); ++n)
    mask[n] = density >= 1.0 || field[n] > threshold;
  return mask;
}

void
run (benchmark::State& state, const std::vector<std::uint8_t>& mask, std::size_t top)
{
  pcl::MaxVolumeBox search (kDims, kWrap);
  std::vector<pcl::IndexBox> boxes;
  std::size_t first_volume = 0;
  for (auto _ : state)
  {
    search.setInputMask (mask);
    search.computeTop (top, boxes);
    benchmark::DoNotOptimize (boxes.data ());
    first_volume = boxes.empty () ? 0 : boxes[0].volume ();
  }
  state.counters["top1_volume"] = static_cast<double> (first_volume);
  state.counters["boxes"] = static_cast<double> (boxes.size ());
}

void
BM_MaxVolumeBox_Random (benchmark::State& state)
{
  run (state, randomMask (state.range (0) / 100.0, 42), static_cast<std::size_t> (state.range (1)));
}

void
BM_MaxVolumeBox_Clustered (benchmark::State& state)
{
  run (state, clusteredMask (state.range (0) / 100.0, 42), static_cast<std::size_t> (state.range (1)));
}

// The exhaustive reference, once, on a small clustered case for scale (it is O(n^6) cell visits
// on the full grid, so only a 15 × 20 × 7 slice).
void
BM_MaxVolumeBox_ExhaustiveReference_15x20x7 (benchmark::State& state)
{
  const std::array<int, 3> dims{15, 20, 7};
  std::mt19937 rng (5);
  std::vector<std::uint8_t> mask (15 * 20 * 7);
  for (auto& m : mask)
    m = (rng () % 100) < static_cast<unsigned> (state.range (0));
  pcl::IndexBox box;
  for (auto _ : state)
    benchmark::DoNotOptimize (
      pcl::grasp_envelope::reference::maxVolumeBoxExhaustive (dims, {false, true, false}, mask, box));
  pcl::MaxVolumeBox fast (dims, {false, true, false});
  fast.setInputMask (mask);
  pcl::IndexBox fast_box;
  fast.compute (fast_box);
  state.counters["agrees"] = fast_box == box ? 1.0 : 0.0;
}

} // namespace

BENCHMARK (BM_MaxVolumeBox_Random)
  ->ArgsProduct ({{30, 60, 80, 90, 95, 100}, {1, 5}})
  ->ArgNames ({"density_pct", "top"})
  ->Unit (benchmark::kMicrosecond);
BENCHMARK (BM_MaxVolumeBox_Clustered)
  ->ArgsProduct ({{10, 30, 50, 70, 90}, {1, 5}})
  ->ArgNames ({"density_pct", "top"})
  ->Unit (benchmark::kMicrosecond);
BENCHMARK (BM_MaxVolumeBox_ExhaustiveReference_15x20x7)
  ->Arg (50)
  ->Arg (90)
  ->ArgNames ({"density_pct"})
  ->Unit (benchmark::kMillisecond);

BENCHMARK_MAIN ();
