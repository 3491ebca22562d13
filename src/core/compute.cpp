#include "core/compute.h"

#include <ATen/Parallel.h>
#include <ATen/Version.h>
#include <dlfcn.h>
#include <link.h>
#include <malloc.h>
#include <torch/cuda.h>
#include <torch/version.h>
#include <unistd.h>

#include <climits>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/torch_info.h"

namespace craft {

namespace {

int collect_library(struct dl_phdr_info* info, size_t, void* data) {
  auto* paths = static_cast<std::vector<std::string>*>(data);
  if (info->dlpi_name && info->dlpi_name[0]) paths->emplace_back(info->dlpi_name);
  return 0;
}

bool contains(const std::string& text, const char* needle) {
  return text.find(needle) != std::string::npos;
}

}  // namespace

BlasInfo detect_blas() {
  std::vector<std::string> paths;
  dl_iterate_phdr(collect_library, &paths);
  BlasInfo info;
  info.name = "none";
  for (const auto& path : paths) {
    const std::string file = std::filesystem::path(path).filename().string();
    if (file.rfind("libblas.so", 0) != 0 && file.rfind("libopenblas", 0) != 0 &&
        file.rfind("libmkl_rt", 0) != 0) {
      continue;
    }
    std::error_code ec;
    const std::string resolved = std::filesystem::canonical(path, ec).string();
    info.library_path = ec ? path : resolved;
    // Debian's alternatives: /usr/lib/<triplet>/blas/ is netlib's reference implementation;
    // openblas-pthread/, openblas-openmp/, blis-*/ and atlas/ are the optimised ones.
    if (contains(info.library_path, "openblas")) {
      info.name = "openblas";
    } else if (contains(info.library_path, "blis")) {
      info.name = "blis";
    } else if (contains(info.library_path, "mkl")) {
      info.name = "mkl";
    } else if (contains(info.library_path, "atlas")) {
      info.name = "atlas";
    } else if (contains(info.library_path, "/blas/")) {
      info.name = "reference";
      info.reference = true;
    } else {
      info.name = "unknown";
    }
    if (info.name == "openblas" || info.name == "mkl") break;
  }
  return info;
}

std::string blas_warning(const BlasInfo& info) {
  if (!info.reference) return "";
  return "craft: warning: libtorch is using the reference BLAS (" + info.library_path +
         "), about 18x slower than OpenBLAS for the policy networks. Install it with "
         "'apt-get install libopenblas0-pthread' (scripts/install_deps.sh does), or select it "
         "with 'update-alternatives --config libblas.so.3-x86_64-linux-gnu'.";
}

int hardware_threads() {
  const long n = ::sysconf(_SC_NPROCESSORS_ONLN);
  return n > 0 ? static_cast<int>(n) : 1;
}

int resolve_thread_count(int requested) {
  if (requested > 0) return requested;
  if (const char* env = std::getenv("CRAFT_NUM_THREADS")) {
    char* end = nullptr;
    const long n = std::strtol(env, &end, 10);
    if (end == env || *end != '\0' || n <= 0 || n > kMaxThreads) {
      throw UsageError("CRAFT_NUM_THREADS: expected an integer in [1, " +
                       std::to_string(kMaxThreads) + "], found '" + env + "'");
    }
    return static_cast<int>(n);
  }
  return hardware_threads();
}

int configure_threads(int requested) {
  const int threads = resolve_thread_count(requested);
  // libtorch parallelises with OpenMP; a multi-threaded BLAS underneath would oversubscribe,
  // and its thread pool costs more than it gives on the small GEMMs of a control step.
  // OpenBLAS reads OPENBLAS_NUM_THREADS when it is loaded, before main(): too late for the
  // environment, so ask it directly when it is the BLAS in the process.
  ::setenv("OPENBLAS_NUM_THREADS", "1", 0);
  using SetThreads = void (*)(int);
  if (auto* set_blas_threads =
          reinterpret_cast<SetThreads>(::dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) {
    set_blas_threads(1);
  }
  at::set_num_threads(threads);
  return at::get_num_threads();
}

bool configure_allocator() {
#ifdef __GLIBC__
  if (std::getenv("MALLOC_MMAP_THRESHOLD_") || std::getenv("MALLOC_TRIM_THRESHOLD_")) {
    return false;
  }
  // Fixing the mmap threshold also stops glibc's dynamic adjustment of both thresholds.
  const bool mmap_set = ::mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024) == 1;
  const bool trim_set = ::mallopt(M_TRIM_THRESHOLD, INT_MAX) == 1;
  return mmap_set && trim_set;
#else
  return false;
#endif
}

bool cuda_available() {
  return torch::cuda::is_available();
}

std::string resolve_device(const std::string& requested) {
  if (requested == "cpu") return "cpu";
  if (requested == "auto") return cuda_available() ? "cuda" : "cpu";
  if (requested == "cuda") {
    if (!cuda_available()) {
      throw Error(
          "compute.device: expected a CUDA device, found none (the linked libtorch has "
          "no CUDA or no GPU is visible); use 'cpu' or 'auto'");
    }
    return "cuda";
  }
  throw Error("compute.device: expected one of cpu, cuda, auto, found '" + requested + "'");
}

std::string torch_version() {
  return TORCH_VERSION;
}

int torch_num_threads() {
  return at::get_num_threads();
}

}  // namespace craft
