#!/usr/bin/env bash
# Regenerates the evaluation report (docs/evaluation.md, plots in docs/evaluation/) from scratch:
# builds eval/pcl_ge_evaluate, runs it over the simulated scenes (in parallel shards), runs the
# peers' benchmark programs when they are built, and writes the report with
# scripts/evaluation_report.py (matplotlib from Debian's python3-matplotlib, group "eval").
#
# Usage: scripts/evaluate.sh [--reduced] [--check] [--no-build] [--no-deps]
#                            [--results DIR] [--report FILE] [--plots DIR]
#   --reduced   one scene per set at 10 mm, robot views, no sweeps (also PCL_GE_EVAL_REDUCED=1)
#   --no-run    keep the simulator results already in the results folder (regenerate the rest)
#   --check     fail when a listed posture collides with a true mesh, or contact is below 100 %
#               outside the cases eval/known_contact_failures.txt lists
# Environment: PCL_GE_EVAL_JOBS (parallel shards, default nproc), PCL_GE_EVAL_SCENES (scenes per
# scene kind in the full run, default 5), PCL_GE_EVAL_BENCH (0: skip the peers' benchmarks),
# PCL_GE_EVAL_DATA (the real data, default ../shared/data).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "${root}"
reduced="${PCL_GE_EVAL_REDUCED:-0}"
check=0 build=1 deps=1 run=1
results="" report="" plots=""
while [ $# -gt 0 ]; do
  case "$1" in
    --reduced) reduced=1 ;;
    --check) check=1 ;;
    --no-build) build=0 ;;
    --no-deps) deps=0 ;;
    --no-run) run=0 ;;
    --results) results="$2"; shift ;;
    --report) report="$2"; shift ;;
    --plots) plots="$2"; shift ;;
    *) echo "evaluate.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
results="${results:-${root}/build/evaluation}"
report="${report:-${root}/docs/evaluation.md}"
plots="${plots:-${root}/docs/evaluation}"
jobs="${PCL_GE_EVAL_JOBS:-$(nproc)}"
python=/usr/bin/python3
[ -x "${python}" ] || python=python3

if [ "${deps}" = 1 ]; then bash scripts/install_deps.sh eval; fi
if [ "${build}" = 1 ]; then
  if [ ! -f build/CMakeCache.txt ]; then
    generator=()
    command -v ninja >/dev/null && generator=(-G Ninja)
    cmake -S . -B build "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
  fi
  cmake --build build -j "${PCL_GE_JOBS:-2}" --target pcl_ge_evaluate >/dev/null
  if [ "${reduced}" != 1 ] && [ "${PCL_GE_EVAL_BENCH:-1}" != 0 ]; then
    # the peers' benchmark programs in build-bench/ (as scripts/benchmarks.sh builds them; FCL and
    # Open3D when installed: scripts/install_deps.sh bench)
    bash scripts/build_bench.sh bench_envelope bench_tsdf
  fi
fi
evaluate="${root}/build/bin/pcl_ge_evaluate"
[ -x "${evaluate}" ] || { echo "evaluate.sh: ${evaluate} is not built" >&2; exit 1; }

if [ "${reduced}" = 1 ]; then
  args=(--scenes 1 --resolutions 0.01 --handheld off --sweeps off)
  mode="reduced: one shelf and one table scene per target, 10 mm, robot views"
else
  args=(--scenes "${PCL_GE_EVAL_SCENES:-5}" --resolutions 0.005,0.01 --handheld-resolutions 0.01 --sweeps on)
  mode="full"
fi
mkdir -p "${root}/build/cache"
if [ "${run}" = 1 ]; then
  rm -rf "${results}"
  mkdir -p "${results}"
  load_start="$(cut -d' ' -f1-3 /proc/loadavg)"
  start=$(date +%s)
  pids=()
  # Each shard's OpenMP loops on its share of the cores, and idle threads sleep instead of
  # spinning (spinning threads of one shard take the cores of the other).
  omp_threads=$(($(nproc) / jobs))
  [ "${omp_threads}" -ge 1 ] || omp_threads=1
  for ((i = 0; i < jobs; ++i)); do
    OMP_NUM_THREADS="${OMP_NUM_THREADS:-${omp_threads}}" OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-PASSIVE}" \
      "${evaluate}" --out "${results}" --cache "${root}/build/cache" --shard "${i}/${jobs}" "${args[@]}" \
      2>"${results}/log.${i}.txt" &
    pids+=($!)
  done
  status=0
  for p in "${pids[@]}"; do wait "${p}" || status=1; done
  [ "${status}" = 0 ] || { echo "evaluate.sh: pcl_ge_evaluate failed (see ${results}/log.*.txt)" >&2; exit 1; }
  printf '{"load_start": "%s", "load_end": "%s", "seconds": "%s", "jobs": "%s", "threads": "%s"}\n' "${load_start}" \
    "$(cut -d' ' -f1-3 /proc/loadavg)" "$(($(date +%s) - start))" "${jobs}" "${OMP_NUM_THREADS:-${omp_threads}}" \
    >"${results}/meta.sim.json"
fi
[ -f "${results}/meta.sim.json" ] || { echo "evaluate.sh: no simulator results in ${results}" >&2; exit 1; }
start=$(date +%s)
rm -f "${results}/real_mosd.csv" "${results}/real_sequences.csv" "${results}"/bench_*.json
parts=""
part_start=$(date +%s)
part() { # records the seconds of the part just finished
  local now
  now=$(date +%s)
  parts="${parts}${parts:+, }$1 $((now - part_start)) s"
  part_start=${now}
}

# Real data: every labelled object of the mOSD scenes, and the pipeline on the real sequences
# (7-Scenes, the PCD grabber sequence, the arc2017 bin), when the data is there.
data="${PCL_GE_EVAL_DATA:-${root}/../shared/data}"
if [ "${reduced}" != 1 ] && [ -d "${data}/mosd_tabletop" ]; then
  OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-PASSIVE}" "${evaluate}" --out "${results}" --cache "${root}/build/cache" --mosd "${data}" --resolutions 0.01 \
    2>"${results}/log.mosd.txt" || { echo "evaluate.sh: the mOSD evaluation failed" >&2; exit 1; }
  part "mOSD"
fi
if [ "${reduced}" != 1 ] && [ -d "${data}" ]; then
  OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-PASSIVE}" "${evaluate}" --out "${results}" --cache "${root}/build/cache" --sequences "${data}" \
    2>"${results}/log.sequences.txt" || { echo "evaluate.sh: the sequences' evaluation failed (see ${results}/log.sequences.txt)" >&2; exit 1; }
  part "real sequences"
fi

# The peers, in the same run, when their programs are built (build-bench/, or build/ with
# PCL_GE_BUILD_BENCH=ON): extraction
# against the fair FCL brute force, fusion against Open3D's ScalableTSDFVolume and VoxelBlockGrid
# (the same threads, PCL_GE_BENCH_THREADS, default 2).
if [ "${PCL_GE_EVAL_BENCH:-1}" != 0 ] && [ "${reduced}" != 1 ]; then
  bench_filter() {
    case "$1" in
      bench_envelope) echo '^BM_extract(_fcl)?/' ;;
      bench_tsdf) echo '^BM_integrate_(5mm|10mm|open3d_scalable|open3d_vbg)' ;;
    esac
  }
  for name in bench_envelope bench_tsdf; do
    b="build-bench/bin/${name}"
    [ -x "${b}" ] || b="build/bin/${name}" # a build/ configured with PCL_GE_BUILD_BENCH=ON
    [ -x "${b}" ] || continue
    "${b}" --benchmark_format=json --benchmark_min_time=0.05 \
      --benchmark_filter="$(bench_filter "${name}")" >"${results}/${name}.json" 2>"${results}/log.${name}.txt" \
      || rm -f "${results}/${name}.json"
    part "${name}"
  done
fi
seconds=$(($(date +%s) - start))
commit="$(git rev-parse --short HEAD 2>/dev/null || echo unknown)"
if ! git diff --quiet HEAD -- . ':!docs/evaluation.md' ':!docs/evaluation' 2>/dev/null; then commit="${commit} (with local changes)"; fi
cpu="$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')"
"${python}" - "${results}" "${commit}" "${cpu:-unknown}" "$(nproc)" "${seconds}" "${mode}" \
  "scripts/evaluate.sh$([ "${reduced}" = 1 ] && echo ' --reduced')" "$(cut -d' ' -f1-3 /proc/loadavg)" \
  "${parts:-none}" <<'PY'
import json, sys
results, commit, cpu, nproc, seconds, mode, command, load_now, parts = sys.argv[1:10]
sim = json.load(open(results + "/meta.sim.json"))
meta = {"commit": commit, "cpu": cpu, "nproc": nproc, "mode": mode, "command": command,
        "load_start": sim["load_start"], "load_end": sim["load_end"], "jobs": sim.get("jobs", "?"),
        "seconds": "%s (simulator, %s parallel shards of %s OpenMP thread(s) each) + %s (real data, peers)" % (
            sim["seconds"], sim.get("jobs", "?"), sim.get("threads", "?"), seconds),
        "load_report": load_now, "parts": parts}
json.dump(meta, open(results + "/meta.json", "w"))
PY
check_args=()
[ "${check}" = 1 ] && check_args=(--check --known "${root}/eval/known_contact_failures.txt")
"${python}" scripts/evaluation_report.py "${results}" "${report}" "${plots}" --meta "${results}/meta.json" \
  "${check_args[@]}"
echo "evaluate.sh: ${report} (${seconds} s)"
