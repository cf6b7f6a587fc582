#!/usr/bin/env bash
# CI's second stage: the test suite again in an AddressSanitizer + UndefinedBehaviorSanitizer
# build (build-sanitize/, -DPCL_GE_SANITIZE=address,undefined), failing on any report.
# Environment: PCL_GE_JOBS (default 2); PCL_GE_SANITIZE_LABELS, a ctest label regex selecting
# the suites to run (default: all); PCL_GE_SANITIZE_EXCLUDE, a ctest name regex to leave out
# (default: the packaging and documentation checks, which build nothing of ours under the
# sanitizers).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "${root}"
"${root}/scripts/install_deps.sh" build core test
generator=()
if [ ! -f build-sanitize/CMakeCache.txt ] && command -v ninja >/dev/null; then generator=(-G Ninja); fi
cmake -S . -B build-sanitize "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPCL_GE_BUILD_TESTS=ON \
  -DPCL_GE_SANITIZE=address,undefined >/dev/null
cmake --build build-sanitize -j "${PCL_GE_JOBS:-2}"
# Leak checking is off: VTK, X11 and OpenMP keep process-lifetime allocations that LeakSanitizer
# reports as leaks. Memory errors and undefined behaviour abort the test (exit code 1).
export ASAN_OPTIONS="detect_leaks=0:abort_on_error=0:exitcode=1:detect_stack_use_after_return=0:${ASAN_OPTIONS:-}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:exitcode=1:${UBSAN_OPTIONS:-}"
select=()
if [ -n "${PCL_GE_SANITIZE_LABELS:-}" ]; then select=(-L "${PCL_GE_SANITIZE_LABELS}"); fi
exclude="${PCL_GE_SANITIZE_EXCLUDE-^(install_consumers|doxygen|layering)$}"
exec "${root}/scripts/with_display.sh" ctest --test-dir build-sanitize --output-on-failure -j "${PCL_GE_JOBS:-2}" \
  "${select[@]}" ${exclude:+-E "${exclude}"}
