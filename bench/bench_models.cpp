// Benchmarks of src/models (Google Benchmark), registered with BENCHMARK().
//
// BM_PolicyQuery: one select-action query of the CPU default policy (configs/act_cpu.json) at
// batch 1, from three 120x160 uint8 camera frames (resize + normalise + forward).
// BM_PolicyForward: the network alone (latent 0, eval, inference mode) of the same policy at
// batch 1 on normalized inputs: what the ONNX export's graph computes, which
// bench/onnx_latency.py times under ONNX Runtime in the same run.
// BM_PolicyTrainStep: one AdamW training step (forward with the CVAE posterior, ACT loss,
// backward, clip at 10, step) of the same network at batch 8; bench/reference_act_step.py
// times the same step in PyTorch at the same size and thread count.

#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <string>

#include "core/config.h"
#include "models/act.h"
#include "policy/act_policy.h"
#include "policy/policy_config.h"

namespace {

using craft::models::ActOptions;

craft::policy::PolicyRunConfig cpu_config() {
  const std::string path = std::string(CRAFT_SOURCE_DIR) + "/configs/act_cpu.json";
  return craft::policy::policy_run_config_from_json(craft::load_config(path, {}), path);
}

void BM_PolicyQuery(benchmark::State& state) {
  const auto config = cpu_config();
  torch::manual_seed(0);
  craft::policy::PolicyConfig inference = config.policy;
  craft::policy::ActPolicy policy(config.model, inference);
  craft::policy::PolicyObservation obs;
  for (int64_t c = 0; c < config.model.num_cameras(); ++c) {
    obs.images.push_back(torch::randint(0, 256, {120, 160, 3}, torch::kUInt8));
  }
  obs.qpos = torch::randn({config.model.qpos_dim});
  for (auto _ : state) {
    benchmark::DoNotOptimize(policy.select_action(obs));
  }
  state.counters["threads"] = torch::get_num_threads();
}
BENCHMARK(BM_PolicyQuery)->Unit(benchmark::kMillisecond)->MinTime(3.0);

void BM_PolicyForward(benchmark::State& state) {
  const ActOptions o = cpu_config().model;
  torch::manual_seed(0);
  craft::models::Act net(o);
  net->eval();
  c10::InferenceMode inference;
  craft::models::ActInputs in;
  in.images = torch::randn({1, o.num_cameras(), 3, o.image_height, o.image_width});
  in.qpos = torch::randn({1, o.qpos_dim});
  for (auto _ : state) {
    benchmark::DoNotOptimize(net->forward(in).actions);
  }
  state.counters["threads"] = torch::get_num_threads();
}
BENCHMARK(BM_PolicyForward)->Unit(benchmark::kMillisecond)->MinTime(3.0);

void BM_PolicyTrainStep(benchmark::State& state) {
  const auto config = cpu_config();
  const ActOptions& o = config.model;
  const int64_t batch = state.range(0);
  torch::manual_seed(0);
  craft::models::Act net(o);
  net->train();
  craft::models::ActInputs in;
  in.images = torch::randn({batch, o.num_cameras(), 3, o.image_height, o.image_width});
  in.qpos = torch::randn({batch, o.qpos_dim});
  in.actions = torch::randn({batch, o.chunk_size, o.action_dim});
  in.is_pad = torch::zeros({batch, o.chunk_size}, torch::kBool);
  in.is_pad[0].slice(0, o.chunk_size / 2).fill_(true);
  torch::optim::AdamW opt(net->parameters(), torch::optim::AdamWOptions(1e-4).weight_decay(1e-4));
  for (auto _ : state) {
    const auto loss = net->loss(net(in), in);
    opt.zero_grad();
    loss.loss.backward();
    torch::nn::utils::clip_grad_norm_(net->parameters(), 10.0);
    opt.step();
    benchmark::DoNotOptimize(loss.loss.item<float>());
  }
  state.counters["threads"] = torch::get_num_threads();
}
BENCHMARK(BM_PolicyTrainStep)
    ->Arg(8)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3)
    ->Repetitions(3)
    ->ReportAggregatesOnly(true);

}  // namespace
