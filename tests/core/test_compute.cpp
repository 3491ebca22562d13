#include <gtest/gtest.h>
#include <sys/resource.h>

#include <cstdlib>
#include <cstring>
#include <vector>

#include "core/compute.h"
#include "core/error.h"
#include "core/torch_info.h"
#include "test_util.h"

namespace craft {
namespace {

TEST(Compute, ExplicitThreadCountIsApplied) {
  EXPECT_EQ(configure_threads(1), 1);
  EXPECT_EQ(torch_num_threads(), 1);
  EXPECT_EQ(configure_threads(2), 2);
}

TEST(Compute, EnvironmentThreadCountIsValidated) {
  ::setenv("CRAFT_NUM_THREADS", "3", 1);
  EXPECT_EQ(resolve_thread_count(0), 3);
  EXPECT_EQ(resolve_thread_count(2), 2);
  ::setenv("CRAFT_NUM_THREADS", "lots", 1);
  EXPECT_THROW(resolve_thread_count(0), UsageError);
  ::unsetenv("CRAFT_NUM_THREADS");
  EXPECT_EQ(resolve_thread_count(0), hardware_threads());
}

long minor_faults() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_minflt;
}

// A training step's pattern: many mid-size buffers touched, then all freed. glibc's default
// trims the freed top of the heap, so every cycle page-faults its 64 MiB back in (16,384
// faults); with the allocator configured, later cycles reuse the memory.
TEST(Compute, ConfiguredAllocatorReusesFreedMemory) {
  if (std::getenv("MALLOC_MMAP_THRESHOLD_") || std::getenv("MALLOC_TRIM_THRESHOLD_")) {
    GTEST_SKIP() << "MALLOC_*_THRESHOLD_ set in the environment: the user's setting wins";
  }
  if (test::kAddressSanitizer)
    GTEST_SKIP() << "under ASan, malloc is ASan's: glibc's mallopt has no say";
  ASSERT_TRUE(configure_allocator());
  constexpr size_t kBlock = 8u << 20;
  auto cycle = [] {
    std::vector<char*> blocks;
    for (int i = 0; i < 8; ++i) {
      blocks.push_back(static_cast<char*>(std::malloc(kBlock)));
      std::memset(blocks.back(), i + 1, kBlock);
    }
    long sum = 0;
    for (char* b : blocks) sum += *reinterpret_cast<volatile char*>(b + kBlock / 2);
    for (char* b : blocks) std::free(b);
    return sum;
  };
  EXPECT_EQ(cycle() + cycle(), 72);
  const long before = minor_faults();
  for (int i = 0; i < 3; ++i) cycle();
  EXPECT_LT(minor_faults() - before, 300) << "freed memory went back to the kernel";
}

TEST(Compute, BlasIsDetectedAndWarningMatchesIt) {
  const BlasInfo info = detect_blas();
  EXPECT_FALSE(info.library_path.empty()) << "libtorch should pull in libblas.so.3";
  EXPECT_EQ(blas_warning(info).empty(), !info.reference);
  BlasInfo reference;
  reference.reference = true;
  reference.library_path = "/usr/lib/x86_64-linux-gnu/blas/libblas.so.3";
  EXPECT_NE(blas_warning(reference).find("reference BLAS"), std::string::npos);
}

TEST(Compute, DeviceResolution) {
  EXPECT_EQ(resolve_device("cpu"), "cpu");
  EXPECT_EQ(resolve_device("auto"), cuda_available() ? "cuda" : "cpu");
  if (!cuda_available()) {
    EXPECT_THROW(resolve_device("cuda"), Error);
  }
  EXPECT_THROW(resolve_device("gpu"), Error);
}

}  // namespace
}  // namespace craft
