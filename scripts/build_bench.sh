#!/usr/bin/env bash
# Builds the named targets in build-bench/, the build with the benchmark programs
# (-DPCL_GE_BUILD_BENCH=ON, tests off), configuring it on first use. Used by
# scripts/benchmarks.sh and scripts/evaluate.sh; the peers (FCL, Open3D) are compiled in when
# installed (scripts/install_deps.sh bench).
# Usage: scripts/build_bench.sh TARGET...    Environment: PCL_GE_JOBS (default 2)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
[ $# -gt 0 ] || { echo "build_bench.sh: name the targets to build" >&2; exit 2; }
if [ ! -f build-bench/CMakeCache.txt ]; then
  generator=()
  command -v ninja >/dev/null && generator=(-G Ninja)
  cmake -S . -B build-bench "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DPCL_GE_BUILD_BENCH=ON -DPCL_GE_BUILD_TESTS=OFF >/dev/null
fi
cmake --build build-bench -j "${PCL_GE_JOBS:-2}" --target "$@" >/dev/null
