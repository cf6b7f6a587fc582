#!/usr/bin/env bash
# Runs every row of the performance goals (docs/performance.md, "Goals in one run") in one run,
# each beside its peer: TSDF integration against Open3D's ScalableTSDFVolume and VoxelBlockGrid
# at matched threads, ray casting, envelope extraction against the fair FCL brute force, the
# box search, the collision-map precompute, memory per voxel and the 5 mm aisle, and the
# default pipeline run as a whole process. Writes every program's Google Benchmark JSON, its
# /usr/bin/time -v figures, and a summary table (medians, ratios, goal met or not) to the
# results folder, and prints the table.
#
# Usage: scripts/benchmarks.sh [--no-deps] [--no-build] [--out DIR] [--repetitions N]
#   --no-deps      do not install the Debian packages of the groups build, core and bench
#   --no-build     use the programs already in build-bench/
#   --out DIR      results folder (default build-bench/results)
#   --repetitions  repetitions per row (default 5); the summary takes their median
# Environment: PCL_GE_JOBS (build jobs, default 2), PCL_GE_BENCH_THREADS (threads of the
# integration rows, ours and Open3D's; default 2).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "${root}"
deps=1 build=1 out="" reps=5
while [ $# -gt 0 ]; do
  case "$1" in
    --no-deps) deps=0 ;;
    --no-build) build=0 ;;
    --out) out="$2"; shift ;;
    --repetitions) reps="$2"; shift ;;
    *) echo "benchmarks.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
case "${reps}" in
  '' | *[!0-9]*) echo "benchmarks.sh: --repetitions needs a positive whole number, not '${reps}'" >&2; exit 2 ;;
esac
[ "${reps}" -ge 1 ] && [ "${reps}" -le 100 ] || { echo "benchmarks.sh: --repetitions must be 1-100" >&2; exit 2; }
out="${out:-${root}/build-bench/results}"
bin="${root}/build-bench/bin"
programs=(bench_tsdf bench_envelope bench_max_volume_box bench_collision_map pcl_ge_pipeline)

if [ "${deps}" = 1 ]; then bash scripts/install_deps.sh build core bench; fi
if [ "${build}" = 1 ]; then bash scripts/build_bench.sh "${programs[@]}"; fi
for p in "${programs[@]}"; do
  [ -x "${bin}/${p}" ] || { echo "benchmarks.sh: ${bin}/${p} is not built" >&2; exit 1; }
done
rm -rf "${out}"
mkdir -p "${out}"

# One program run: its JSON, its log, its whole-process figures and the load at its start.
run () {
  local name="$1" program="$2"
  shift 2
  cut -d' ' -f1 /proc/loadavg >"${out}/${name}.load"
  if ! /usr/bin/time -v -o "${out}/${name}.time" "${bin}/${program}" --benchmark_format=console \
    --benchmark_out="${out}/${name}.json" --benchmark_out_format=json \
    --benchmark_repetitions="${reps}" "$@" >"${out}/${name}.log" 2>&1; then
    echo "benchmarks.sh: ${program} failed (see ${out}/${name}.log)" >&2
    exit 1
  fi
  echo "benchmarks.sh: ${name} done"
}

# (Benchmark names join a capture's name with "/" or "_", by Google Benchmark's version.)
run integration bench_tsdf --benchmark_filter='^BM_integrate(_open3d)?[/_](5mm|10mm|scalable_5mm|scalable_10mm|vbg_5mm|vbg_10mm)(/|$)'
run raycast bench_tsdf --benchmark_filter='^BM_raycast[/_](zbuffer|embree)[/_]5mm(/|$)'
run aisle bench_tsdf --benchmark_filter='^BM_memory_aisle[/_]5mm(/|$)' --benchmark_repetitions=1
run extraction bench_envelope --benchmark_filter='^BM_extract[/_](10mm|5mm)(/|$)|^BM_extract_fcl[/_](10mm|5mm)(/|$)'
run box_search bench_max_volume_box --benchmark_filter='^BM_MaxVolumeBox_(Clustered|Random)/density_pct:(50|90)/top:(1|5)(/|$)'
run precompute bench_collision_map --benchmark_filter='^BM_CollisionMap_Precompute/sphere:0/parallel_jaw:0/mm:5/threads:2(/|$)'

# The default pipeline run: once to fill the collision-map cache, then the measured warm run.
pipeline_out="${out}/pipeline"
bash scripts/with_display.sh "${bin}/pcl_ge_pipeline" --out "${pipeline_out}" --cache-dir "${out}/cache" \
  >"${out}/pipeline_cold.log" 2>&1 || { echo "benchmarks.sh: pcl_ge_pipeline failed (see ${out}/pipeline_cold.log)" >&2; exit 1; }
cut -d' ' -f1 /proc/loadavg >"${out}/pipeline.load"
# The display starts outside the measured process (its start-up is not the program's time).
bash scripts/with_display.sh /usr/bin/time -v -o "${out}/pipeline.time" "${bin}/pcl_ge_pipeline" \
  --out "${pipeline_out}" --cache-dir "${out}/cache" >"${out}/pipeline.log" 2>&1 \
  || { echo "benchmarks.sh: pcl_ge_pipeline failed (see ${out}/pipeline.log)" >&2; exit 1; }

commit="$(git rev-parse --short HEAD 2>/dev/null || echo unknown)"
git diff --quiet HEAD -- . 2>/dev/null || commit="${commit} (with local changes)"
python3 scripts/benchmark_summary.py "${out}" --commit "${commit}" | tee "${out}/summary.md"
