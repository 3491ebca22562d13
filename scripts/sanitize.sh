#!/usr/bin/env bash
# CI's sanitizer stage (after scripts/test.sh): builds CRAFT with clang under AddressSanitizer
# and UBSan, with the libFuzzer harnesses (-DCRAFT_FUZZ=ON), into ./build-asan; runs the unit
# tests there; then fuzzes each harness from its seeds (a fixed number of runs, below).
# Any sanitizer report, crash, hang or uncaught exception fails it. docs/fuzzing.md.
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${CRAFT_ASAN_BUILD_DIR:-build-asan}
fuzz_seconds=${CRAFT_FUZZ_SECONDS:-}
# A fixed libFuzzer seed and a fixed number of runs per harness (about 30 s each here): CI's
# smoke then tries the same inputs every time, so a red stage means the change broke something.
# CRAFT_FUZZ_SECONDS (a time limit instead) or another CRAFT_FUZZ_SEED explores further.
fuzz_seed=${CRAFT_FUZZ_SEED:-1}
declare -A fuzz_runs=([fuzz_episode]=1500 [fuzz_npy]=150000 [fuzz_config]=80000
                      [fuzz_bundle]=15000 [fuzz_runtime_step]=500)
# Not fuzz_episode_file: it reaches libhdf5's own file parser, which crashes on some malformed
# files inside the library (docs/fuzzing.md); fuzz_episode covers the reader.
harnesses=(fuzz_episode fuzz_npy fuzz_config fuzz_bundle fuzz_runtime_step)

bash scripts/install_deps.sh  # clang and libFuzzer among them

# -O1 with line tables only: file:line in every report without full debug info on the libtorch
# sources, which makes objects and links large. Asserts stay on. No benchmarks.
CC=clang CXX=clang++ cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" \
  -DCRAFT_FUZZ=ON -DCRAFT_BUILD_BENCHMARKS=OFF
start=$SECONDS
cmake --build "$build_dir" -j "$(nproc)"
echo "sanitize: build took $((SECONDS - start)) s"

# No ASan suppressions: LeakSanitizer, ODR and container checks stay on. UBSan reports abort
# (-fno-sanitize-recover, cmake/CraftSanitize.cmake); this prints where.
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1}
export EGL_PLATFORM=surfaceless
scratch=$(mktemp -d "${TMPDIR:-/tmp}/craft-sanitize-XXXXXX")
trap 'rm -rf "$scratch"' EXIT

start=$SECONDS
mkdir "$scratch/ctest"
TMPDIR=$scratch/ctest ctest --test-dir "$build_dir" -L unit --output-on-failure -j "$(nproc)"
if [ -n "$(ls -A "$scratch/ctest")" ]; then
  echo "error: the tests left these in $scratch/ctest (a test scratch folder must be a test::TempDir):" >&2
  ls -A "$scratch/ctest" >&2
  exit 1
fi
echo "sanitize: unit tests took $((SECONDS - start)) s"

# The fuzz smoke. New inputs go to a scratch corpus (the first folder), never into the tree; a
# crash input is written to build-asan/fuzz-artifacts/ to be fixed and kept as a regression.
mkdir -p "$build_dir/fuzz-artifacts"
start=$SECONDS
for h in "${harnesses[@]}"; do
  mkdir -p "$scratch/corpus-$h"
  seeds=(fuzz/corpus/"$h")
  [ -d "tests/fuzz_regressions/$h" ] && seeds+=("tests/fuzz_regressions/$h")
  if [ -n "$fuzz_seconds" ]; then limit=(-max_total_time="$fuzz_seconds"); else limit=(-runs="${fuzz_runs[$h]}"); fi
  # fuzz/lsan.supp: one leak inside libtorch's zip reader on malformed archives (it says why).
  LSAN_OPTIONS=suppressions=$PWD/fuzz/lsan.supp:print_suppressions=0 \
    TMPDIR=$scratch "$build_dir/bin/$h" "${limit[@]}" -seed="$fuzz_seed" -timeout=10 \
    -rss_limit_mb=4096 -print_final_stats=1 -artifact_prefix="$build_dir/fuzz-artifacts/$h-" \
    "$scratch/corpus-$h" "${seeds[@]}" >"$scratch/$h.log" 2>&1 || {
    tail -n 60 "$scratch/$h.log" >&2
    echo "sanitize: $h failed; its input is in $build_dir/fuzz-artifacts/" >&2
    exit 1
  }
  echo "sanitize: $h: $(grep -m1 'stat::number_of_executed_units' "$scratch/$h.log" |
    awk '{print $2}') executions"
done
echo "sanitize: fuzz smoke took $((SECONDS - start)) s"
