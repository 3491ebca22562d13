#include <gtest/gtest.h>

#include <cstdlib>

#include "core/compute.h"
#include "core/error.h"
#include "core/torch_info.h"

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
