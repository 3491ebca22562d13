#!/usr/bin/env bash
# The README's main job: installs what is needed, builds, and runs `craft demo`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
CRAFT_BUILD_TARGET=craft_cli bash scripts/build.sh
export EGL_PLATFORM=surfaceless
build_dir=${CRAFT_BUILD_DIR:-build}
"$build_dir/bin/craft" demo "$@"
