#!/usr/bin/env bash
# libFuzzer runs of the parsers (test/fuzz/fuzz_<parser>.cpp) in build-fuzz/, a clang build
# with -fsanitize=fuzzer,address,undefined of only the libraries the targets need.
# Usage: scripts/fuzz.sh [build]                 configure and build every fuzz target
#        scripts/fuzz.sh run PARSER [SECONDS]    fuzz one parser (default 600 s) from its seed
#                                                corpus into build-fuzz/corpus/PARSER; crashes
#                                                go to build-fuzz/crashes/PARSER/
#        scripts/fuzz.sh list                    the parsers
# Environment: PCL_GE_JOBS (default 2), PCL_GE_FUZZ_ARGS (extra libFuzzer flags, e.g.
# "-max_len=65536"). A crash input, once fixed, goes into test/fuzz/corpus/PARSER/ as a
# regression input: the normal test build replays every corpus (ctest -L fuzz).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "${root}"
command="${1:-build}"
parsers() { for f in test/fuzz/fuzz_*.cpp; do basename "${f}" .cpp | sed 's/^fuzz_//'; done; }
case "${command}" in
  list)
    parsers
    exit 0
    ;;
  build)
    "${root}/scripts/install_deps.sh" build core fuzz
    generator=()
    if [ ! -f build-fuzz/CMakeCache.txt ] && command -v ninja >/dev/null; then generator=(-G Ninja); fi
    CC="${CC:-clang-14}" CXX="${CXX:-clang++-14}" cmake -S . -B build-fuzz "${generator[@]}" \
      -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPCL_GE_FUZZ=ON >/dev/null
    cmake --build build-fuzz -j "${PCL_GE_JOBS:-2}" --target fuzz_targets
    ;;
  run)
    parser="${2:?usage: scripts/fuzz.sh run PARSER [SECONDS]}"
    seconds="${3:-600}"
    binary="build-fuzz/bin/fuzz_${parser}"
    [ -x "${binary}" ] || { echo "fuzz.sh: ${binary} is not built (scripts/fuzz.sh build)" >&2; exit 2; }
    mkdir -p "build-fuzz/corpus/${parser}" "build-fuzz/crashes/${parser}"
    # OpenMP (tsdf) is not instrumented; leaks of process-lifetime singletons are not findings
    export ASAN_OPTIONS="detect_leaks=0:${ASAN_OPTIONS:-}"
    export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:${UBSAN_OPTIONS:-}"
    export OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}"
    # shellcheck disable=SC2086
    exec "${binary}" -max_total_time="${seconds}" -rss_limit_mb=4096 -timeout=20 -print_final_stats=1 \
      -artifact_prefix="build-fuzz/crashes/${parser}/" ${PCL_GE_FUZZ_ARGS:-} \
      "build-fuzz/corpus/${parser}" "test/fuzz/corpus/${parser}"
    ;;
  *)
    echo "usage: scripts/fuzz.sh [build|run PARSER [SECONDS]|list]" >&2
    exit 2
    ;;
esac
