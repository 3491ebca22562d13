#include "sim/parallel.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace craft::sim {

int parallel_workers(int workers, int64_t count) {
  return static_cast<int>(std::max<int64_t>(1, std::min<int64_t>(workers, count)));
}

void run_parallel(const SimConfig& config, int64_t count, int workers, Progress& progress,
                  const SimJob& job) {
  std::atomic<int64_t> next{0};
  std::atomic<int64_t> done{0};
  std::mutex error_mutex;
  std::exception_ptr error;
  const auto failed = [&] {
    std::lock_guard<std::mutex> lock(error_mutex);
    return error != nullptr;
  };
  std::vector<std::thread> pool;
  for (int w = 0; w < parallel_workers(workers, count); ++w) {
    pool.emplace_back([&, w] {
      try {
        UnscrewSim sim(config);
        for (int64_t i = next++; i < count && !failed(); i = next++) {
          job(sim, w, i);
          ++done;
        }
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
      }
    });
  }
  while (done.load() < count && !failed()) {
    progress.update(done.load());
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  progress.update(done.load());
  progress.finish();
}

}  // namespace craft::sim
