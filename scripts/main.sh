#!/usr/bin/env bash
# The README's first command: installs what is missing, builds, runs the main job.
# Until the pipeline lands, the main job is pcl_ge_inspect on the shared data root.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"${root}/scripts/install_deps.sh" build core
"${root}/scripts/build.sh"
cd "${root}"
exec build/bin/pcl_ge_inspect "$@"
