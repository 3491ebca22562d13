#pragma once
// Process-wide compute settings: the intra-op thread count, the BLAS that libtorch got, and the
// device. Header is torch-free so that every app and test can include it cheaply.

#include <string>

namespace craft {

struct BlasInfo {
  std::string library_path;  ///< resolved path of the loaded libblas.so.3 ("" when none loaded)
  bool reference = false;    ///< the netlib reference BLAS (about 18x slower than OpenBLAS)
  std::string name;          ///< "openblas", "blis", "reference", "mkl", "none" or "unknown"
};

/// Inspects the libraries mapped into this process.
BlasInfo detect_blas();

/// The warning printed at startup when reference BLAS is loaded, or "" when all is well.
std::string blas_warning(const BlasInfo& info);

/// The most intra-op threads any setting may ask for (a typo of 10**6 would start a million).
inline constexpr int kMaxThreads = 4096;

/// Resolves the thread setting: explicit > 0 wins, then CRAFT_NUM_THREADS, then every core.
int resolve_thread_count(int requested);

/// Sets libtorch's intra-op thread count (and OpenBLAS's to 1: torch parallelises itself).
/// Returns the count in force.
int configure_threads(int requested);

/// Keeps freed memory in the process rather than handing it back to the kernel at every free.
/// With glibc's defaults, each training step or policy query returns its activation buffers
/// and page-faults them back in on the next one: that was 30 % of a CPU training step here
/// (docs/benchmarks.md). Sets glibc's mmap threshold to its 32 MiB maximum and the trim
/// threshold to 2 GiB, unless MALLOC_MMAP_THRESHOLD_ / MALLOC_TRIM_THRESHOLD_ are set in the
/// environment (the user's choice wins). Returns whether it changed anything; a no-op
/// elsewhere than glibc.
bool configure_allocator();

/// Number of online cores.
int hardware_threads();

/// "cpu" or "cuda": "auto" picks cuda when the linked libtorch has it and a GPU is visible;
/// "cuda" without one is an Error.
std::string resolve_device(const std::string& requested);

/// Whether the linked libtorch was built with CUDA and sees a device.
bool cuda_available();

}  // namespace craft
