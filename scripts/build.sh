#!/usr/bin/env bash
# Configures (once) and builds build/ incrementally. Extra arguments go to cmake at configure time.
# Environment: PCL_GE_JOBS (default 2), PCL_GE_BUILD_TYPE (default RelWithDebInfo).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "${root}"
generator=()
if [ ! -f build/CMakeCache.txt ] && command -v ninja >/dev/null; then generator=(-G Ninja); fi
cmake -S . -B build "${generator[@]}" -DCMAKE_BUILD_TYPE="${PCL_GE_BUILD_TYPE:-RelWithDebInfo}" "$@" >/dev/null
cmake --build build -j "${PCL_GE_JOBS:-2}"
