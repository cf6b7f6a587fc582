#!/usr/bin/env bash
# The README's first command: installs what is missing, builds, runs the main job —
# pcl_ge_pipeline on the built-in simulator, leaving out/envelope.json, out/mesh.ply and
# out/screenshot.png. Extra arguments go to pcl_ge_pipeline (e.g. --pcd-dir DIR, --seed 3).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"${root}/scripts/install_deps.sh" build core
"${root}/scripts/build.sh"
cd "${root}"
if [ -z "${DISPLAY:-}" ]; then
  # the screenshot needs a GL context: render into a virtual X server
  exec xvfb-run -a -s "-screen 0 1280x1024x24" build/bin/pcl_ge_pipeline --out out "$@"
fi
exec build/bin/pcl_ge_pipeline --out out "$@"
