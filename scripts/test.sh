#!/usr/bin/env bash
# The README's second command: installs what is missing, builds, runs the whole test suite.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"${root}/scripts/install_deps.sh" build core test
"${root}/scripts/build.sh" -DPCL_GE_BUILD_TESTS=ON
cd "${root}"
if [ -z "${DISPLAY:-}" ] && command -v xvfb-run >/dev/null; then
  # the viewer's screenshot tests need an X server
  exec xvfb-run -a -s "-screen 0 1280x1024x24" ctest --test-dir build --output-on-failure -j 2
fi
exec ctest --test-dir build --output-on-failure -j 2
