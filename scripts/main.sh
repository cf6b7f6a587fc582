#!/usr/bin/env bash
# The README's first command: installs what is missing, builds, runs the main job —
# pcl_ge_pipeline on the built-in simulator, leaving out/envelope.json, out/mesh.ply and
# out/screenshot.png. Extra arguments go to pcl_ge_pipeline (e.g. --seed 3, --scene table).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"${root}/scripts/install_deps.sh" build core
"${root}/scripts/build.sh"
cd "${root}"
# The screenshot needs a GL context: without DISPLAY, render into a private Xvfb server.
exec "${root}/scripts/with_display.sh" build/bin/pcl_ge_pipeline --out out "$@"
