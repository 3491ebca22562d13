// Estimator inference per control step on one core: the network forward alone
// (BM_EstimatorStep, target <= 0.3 ms for cwt_cnn) and with the streaming tactile transform
// in front (BM_EstimatorStreamStep: 20 new samples = one 50 Hz step at 1 kHz).

#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <random>

#include "core/config.h"
#include "core/fs.h"
#include "estimator/estimator_config.h"
#include "estimator/estimator_model.h"
#include "estimator/online_filter.h"
#include "signals/tactile.h"

namespace {

craft::estimator::EstimatorConfig shipped_config(const std::string& name) {
  const std::string path = std::string(CRAFT_SOURCE_DIR) + "/configs/" + name;
  return craft::estimator::estimator_config_from_json(craft::load_json_file(path), path);
}

void estimator_forward(benchmark::State& state, const std::string& config_name) {
  const craft::estimator::EstimatorConfig config = shipped_config(config_name);
  const auto shape = craft::estimator::estimator_sample_shape(
      config.signals, 1000.0, craft::paper_tactile_geometry(),
      craft::estimator::estimator_input_for(config.model));
  torch::manual_seed(0);
  craft::estimator::EstimatorNet net = craft::estimator::make_estimator_net(config.model, shape);
  net.module->eval();
  std::vector<int64_t> batch = {1};
  batch.insert(batch.end(), shape.begin(), shape.end());
  const torch::Tensor x = torch::randn(batch);
  c10::InferenceMode guard;
  for (int i = 0; i < 10; ++i) net.forward(x);
  for (auto _ : state) benchmark::DoNotOptimize(net.forward(x));
}

void BM_EstimatorStep(benchmark::State& state) {
  estimator_forward(state, "estimator_cwt_cnn.json");
}
BENCHMARK(BM_EstimatorStep)->Unit(benchmark::kMicrosecond);

void BM_EstimatorStepSeqMlp(benchmark::State& state) {
  estimator_forward(state, "estimator_seq_mlp.json");
}
BENCHMARK(BM_EstimatorStepSeqMlp)->Unit(benchmark::kMicrosecond);

void BM_EstimatorStreamStep(benchmark::State& state) {
  const craft::estimator::EstimatorConfig config = shipped_config("estimator_cwt_cnn.json");
  const double rate_hz = 1000.0;
  const auto shape = craft::estimator::estimator_sample_shape(
      config.signals, rate_hz, craft::paper_tactile_geometry(),
      craft::estimator::EstimatorInput::kScalograms);
  torch::manual_seed(0);
  craft::estimator::EstimatorNet net = craft::estimator::make_estimator_net(config.model, shape);
  net.module->eval();
  craft::signals::TactileStream stream(config.signals, rate_hz);
  craft::estimator::AffordanceFilter filter(config.online);
  craft::NdArray<float> samples({20, 2, 5});
  std::mt19937_64 rng(0);
  std::normal_distribution<float> noise(50.0f, 1.0f);
  craft::signals::TactileStepOutput out;
  std::vector<int64_t> batch = {1};
  batch.insert(batch.end(), shape.begin(), shape.end());
  c10::InferenceMode guard;
  double t = 0.0;
  for (auto _ : state) {
    for (auto& v : samples.data) v = noise(rng);
    stream.push(samples);
    stream.outputs(out);
    const torch::Tensor probs = torch::softmax(
        net.forward(torch::from_blob(out.scalograms.data.data(), batch, torch::kFloat)), 1);
    const float* p = probs.data_ptr<float>();
    benchmark::DoNotOptimize(filter.update({p[0], p[1], p[2]}, t));
    t += 0.02;
  }
}
BENCHMARK(BM_EstimatorStreamStep)->Unit(benchmark::kMicrosecond);

}  // namespace
