#!/usr/bin/env bash
# Configures and builds CRAFT into ./build (Release, Ninja, warnings as errors). Extra arguments
# go to CMake. CRAFT_BUILD_TARGET builds one target (scripts/demo.sh builds craft_cli) instead of
# everything; both quick-start scripts configure alike, so the second reuses the first's objects.
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${CRAFT_BUILD_DIR:-build}
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCRAFT_FATAL_WARNINGS=ON "$@"
cmake --build "$build_dir" -j "$(nproc)" ${CRAFT_BUILD_TARGET:+--target "$CRAFT_BUILD_TARGET"}
