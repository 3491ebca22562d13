// Benchmarks of src/distributed (Google Benchmark).
//
// BM_GradientAllReduce/<MB>: one all-reduce (sum) of a float32 buffer of that many MB between
// two ranks over Gloo on the loopback, the ranks being two threads of this process: 59 MB is
// configs/act_cpu.json's gradient (15.6 M parameters), 1 MB the paper CWT+CNN's (0.25 M).
// bench/reference_ddp_step.py times the same all-reduce with PyTorch's torch.distributed.

#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <thread>

#include "distributed/group.h"
#include "distributed/world.h"

namespace {

craft::distributed::WorldSpec rank_of_two(int rank, int port) {
  craft::distributed::WorldSpec world;
  world.rank = rank;
  world.world_size = 2;
  world.master_port = port;
  return world;
}

void BM_GradientAllReduce(benchmark::State& state) {
  const int64_t numel = state.range(0) * 1024 * 1024 / 4;
  const int port = craft::distributed::free_local_port();
  const int64_t iterations = state.max_iterations;
  std::thread other([&] {
    craft::distributed::DistributedGroup group(rank_of_two(1, port), 60.0);
    group.start_backend("cpu");
    torch::Tensor buffer = torch::ones({numel});
    for (int64_t i = 0; i < iterations + 1; ++i) {
      group.allreduce_sum_async(buffer, "bench").wait();
    }
  });
  craft::distributed::DistributedGroup group(rank_of_two(0, port), 60.0);
  group.start_backend("cpu");
  torch::Tensor buffer = torch::ones({numel});
  group.allreduce_sum_async(buffer, "bench").wait();  // warm-up: the connections
  for (auto _ : state) group.allreduce_sum_async(buffer, "bench").wait();
  other.join();
  state.SetBytesProcessed(state.iterations() * numel * 4);
}
BENCHMARK(BM_GradientAllReduce)
    ->Arg(59)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(10)
    ->Repetitions(3)
    ->ReportAggregatesOnly(true)
    ->UseRealTime();

}  // namespace
