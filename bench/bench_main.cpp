// craft_bench: Google Benchmark over the toolkit's hot paths. Runs on one intra-op thread
// unless CRAFT_NUM_THREADS says otherwise, so figures compare with single-threaded references.
// The allocator is configured as `craft` configures it (core/compute.h); run the Python
// references with the same MALLOC_*_THRESHOLD_ values to compare like with like.

#include <benchmark/benchmark.h>

#include <cstdio>

#include "core/compute.h"

int main(int argc, char** argv) {
  const std::string warning = craft::blas_warning(craft::detect_blas());
  if (!warning.empty()) std::fprintf(stderr, "%s\n", warning.c_str());
  craft::configure_threads(craft::resolve_thread_count(1));
  craft::configure_allocator();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
