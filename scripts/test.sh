#!/usr/bin/env bash
# The README's test command: installs what is needed, builds, and runs every test.
# Pass ctest arguments to narrow it, e.g. `scripts/test.sh -L unit` or `-LE slow`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
bash scripts/build.sh
build_dir=${CRAFT_BUILD_DIR:-build}
export EGL_PLATFORM=surfaceless
# The tests' scratch folders go to a folder of their own, which must be empty afterwards: a test
# that leaks one fills the disk over repeated runs (the policy tests write gigabytes).
scratch=$(mktemp -d "${TMPDIR:-/tmp}/craft-ctest-XXXXXX")
trap 'rm -rf "$scratch"' EXIT
TMPDIR=$scratch ctest --test-dir "$build_dir" --output-on-failure -j "$(nproc)" "$@"
if [ -n "$(ls -A "$scratch")" ]; then
  echo "error: the tests left these in $scratch (a test scratch folder must be a test::TempDir):" >&2
  ls -A "$scratch" >&2
  exit 1
fi
