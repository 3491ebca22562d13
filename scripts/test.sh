#!/usr/bin/env bash
# The README's test command: installs what is needed, builds, and runs every test.
# Pass ctest arguments to narrow it, e.g. `scripts/test.sh -L unit` or `-LE slow`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
bash scripts/build.sh -DCRAFT_FATAL_WARNINGS=ON
build_dir=${CRAFT_BUILD_DIR:-build}
export EGL_PLATFORM=surfaceless
ctest --test-dir "$build_dir" --output-on-failure -j "$(nproc)" "$@"
