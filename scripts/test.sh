#!/usr/bin/env bash
# The README's second command: installs what is missing, builds, runs the whole test suite.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"${root}/scripts/install_deps.sh" build core test eval # eval: the reduced evaluation test draws its plots
"${root}/scripts/build.sh" -DPCL_GE_BUILD_TESTS=ON
cd "${root}"
# the viewer's screenshot tests need an X server: a private Xvfb when there is no DISPLAY
exec "${root}/scripts/with_display.sh" ctest --test-dir build --output-on-failure -j 2
