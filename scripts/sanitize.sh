#!/usr/bin/env bash
# CI's second stage: tests again in an AddressSanitizer + UndefinedBehaviorSanitizer build
# (build-sanitize/, -DPCL_GE_SANITIZE=address,undefined), failing on any report.
# Usage: scripts/sanitize.sh            ASan + UBSan (build-sanitize/), the suites below
#        scripts/sanitize.sh --thread   ThreadSanitizer (build-tsan/, PCL_GE_SANITIZE=thread) of
#                                       the concurrency suites (label concurrency) only; also
#                                       PCL_GE_SANITIZE_KIND=thread
# Environment:
#   PCL_GE_JOBS              parallel jobs (default 2)
#   PCL_GE_SANITIZE_LABELS   ctest label regex of the suites to run (default: common|io, the
#                            output helper, the readers and parsers of files; "common|io|apps"
#                            adds every program run as a process; "all" runs every suite)
#   PCL_GE_SANITIZE_FUZZ     fuzz corpora (test/fuzz/corpus/<parser>) replayed too (default: the io
#                            parsers "tum_poses pose_matrix intrinsics depth_png pcd", which need
#                            no library beyond those suites'; "" for none)
#   PCL_GE_SANITIZE_TARGETS  targets to build (default: the test programs of those labels; with
#                            PCL_GE_SANITIZE_LABELS=all, everything)
# A sanitized build of everything takes hours on two loaded cores, so CI builds and runs the
# subset (measured on two cores shared with other builds, load 7: 857 s to build the io library,
# the test support and the suites, 35 s to run them; 15 s unsanitized).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "${root}"
"${root}/scripts/install_deps.sh" build core test
kind="${PCL_GE_SANITIZE_KIND:-address}"
if [ "${1:-}" = "--thread" ]; then kind=thread; fi
if [ "${kind}" = "thread" ]; then
  # Debian's libgomp is not instrumented: one OpenMP thread, so that every thread TSan sees is
  # one the test made (the suites also ask for one integration thread).
  cmake -S . -B build-tsan $(command -v ninja >/dev/null && [ ! -f build-tsan/CMakeCache.txt ] && echo -G Ninja) \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPCL_GE_BUILD_TESTS=ON -DPCL_GE_SANITIZE=thread >/dev/null
  # set before the build too: GoogleTest's discovery runs the suite at build time
  export OMP_NUM_THREADS=1
  export TSAN_OPTIONS="halt_on_error=1:exitcode=66:second_deadlock_stack=1:suppressions=${root}/test/concurrency/tsan.supp:${TSAN_OPTIONS:-}"
  cmake --build build-tsan -j "${PCL_GE_JOBS:-2}" --target test_concurrent_extraction
  exec ctest --test-dir build-tsan --output-on-failure -L '^concurrency$'
fi
labels="${PCL_GE_SANITIZE_LABELS:-common|io}"
generator=()
if [ ! -f build-sanitize/CMakeCache.txt ] && command -v ninja >/dev/null; then generator=(-G Ninja); fi
cmake -S . -B build-sanitize "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPCL_GE_BUILD_TESTS=ON \
  -DPCL_GE_SANITIZE=address,undefined >/dev/null
targets=()
if [ -n "${PCL_GE_SANITIZE_TARGETS:-}" ]; then
  read -r -a targets <<<"${PCL_GE_SANITIZE_TARGETS}"
elif [ "${labels}" != "all" ]; then
  # test/<label>/test_<name>.cpp builds test_<name>
  IFS='|' read -r -a folders <<<"${labels}"
  for folder in "${folders[@]}"; do
    for src in test/"${folder}"/test_*.cpp; do targets+=("$(basename "${src}" .cpp)"); done
  done
fi
fuzz="${PCL_GE_SANITIZE_FUZZ-tum_poses pose_matrix intrinsics depth_png pcd}"
skip_fuzz=()
if [ "${labels}" != "all" ]; then
  for src in test/fuzz/fuzz_*.cpp; do
    parser="$(basename "${src}" .cpp)"
    parser="${parser#fuzz_}"
    if [[ " ${fuzz} " == *" ${parser} "* ]]; then
      [ -z "${PCL_GE_SANITIZE_TARGETS:-}" ] && targets+=("fuzz_${parser}_replay")
    else
      skip_fuzz+=("${parser}")
    fi
  done
fi
if [ ${#targets[@]} -gt 0 ]; then
  cmake --build build-sanitize -j "${PCL_GE_JOBS:-2}" --target "${targets[@]}"
else
  cmake --build build-sanitize -j "${PCL_GE_JOBS:-2}"
fi
# Leak checking is off: VTK, X11 and OpenMP keep process-lifetime allocations that LeakSanitizer
# reports as leaks. Memory errors and undefined behaviour end the test with exit code 1.
export ASAN_OPTIONS="detect_leaks=0:exitcode=1:${ASAN_OPTIONS:-}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:exitcode=1:${UBSAN_OPTIONS:-}"
select=()
if [ "${labels}" != "all" ]; then
  select=(-L "^(${labels}|fuzz)$")
  if [ ${#skip_fuzz[@]} -gt 0 ]; then
    select+=(-E "^fuzz_replay_($(IFS='|'; echo "${skip_fuzz[*]}"))$")
  fi
fi
exec "${root}/scripts/with_display.sh" ctest --test-dir build-sanitize --output-on-failure \
  -j "${PCL_GE_JOBS:-2}" "${select[@]}"
