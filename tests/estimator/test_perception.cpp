// The perception unit: the streaming transform, the network, the warm-up and the filter, one
// control step at a time, against the same parts run by hand.

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <vector>

#include "core/config.h"
#include "estimator/estimator_config.h"
#include "estimator/estimator_input.h"
#include "estimator/estimator_model.h"
#include "estimator/perception.h"
#include "estimator_fixtures.h"
#include "signals/tactile.h"
#include "test_util.h"

namespace craft::estimator {
namespace {

constexpr double kRateHz = 1000.0;
constexpr int64_t kStepSamples = 20;  // 50 Hz control steps

struct Fixture {
  EstimatorConfig config;
  TactileGeometry geometry = paper_tactile_geometry();
  std::vector<int64_t> sample_shape;
  OnlineFilterConfig filter{1.0, 0.0};  // no smoothing, no delay: the state is the argmax

  Fixture() {
    const test::TempDir scratch("perception");
    const std::string path = test::write_paper_estimator_config(scratch.file("estimator.json"));
    config = estimator_config_from_json(load_json_file(path), path);
    sample_shape = estimator_sample_shape(config.signals, kRateHz, geometry,
                                          estimator_input_for(config.model), path);
  }
  /// A network with seeded weights, the same for every call; in training mode (dropout on)
  /// unless `eval`.
  EstimatorNet net(bool eval = true) const {
    torch::manual_seed(7);
    EstimatorNet net = make_estimator_net(config.model, sample_shape);
    if (eval) net.module->eval();
    return net;
  }
};

/// Step k's samples [kStepSamples, S, M]: a vibration whose frequency changes every step.
std::vector<float> step_samples(const TactileGeometry& g, int64_t k) {
  std::vector<float> x(static_cast<size_t>(kStepSamples * g.values_per_sample()));
  for (size_t i = 0; i < x.size(); ++i) {
    const double t = static_cast<double>(k * kStepSamples) + static_cast<double>(i) / 10.0;
    x[i] = static_cast<float>(40.0 +
                              3.0 * std::sin((0.2 + 0.3 * static_cast<double>(k % 4)) * t + i % 7));
  }
  return x;
}

// The unit takes the network in training mode and runs it in eval mode, as the reference.
TEST(Perception, WarmsUpThenEstimatesAsTheStreamAndNetworkDoByHand) {
  const Fixture f;
  Perception unit(f.config, f.net(/*eval=*/false), kRateHz, f.geometry, f.filter);
  EstimatorNet reference = f.net();
  signals::TactileStream stream(f.config.signals, kRateHz, f.geometry);
  const int64_t whole = complete_history_samples(f.config.signals, kRateHz);
  signals::TactileStepOutput features;
  int64_t estimated = 0;
  for (int64_t k = 0; k < whole / kStepSamples + 5; ++k) {
    const std::vector<float> x = step_samples(f.geometry, k);
    const PerceptionStep step = unit.step(x.data(), kStepSamples, 0.02 * static_cast<double>(k));
    stream.push(x.data(), kStepSamples);
    if (stream.samples_seen() < whole) {
      EXPECT_EQ(step, PerceptionStep::kWarmingUp) << k;
      EXPECT_EQ(unit.filter().state(), static_cast<int>(Affordance::kNoContact));
      continue;
    }
    ASSERT_EQ(step, PerceptionStep::kEstimated) << k;
    ++estimated;
    stream.outputs(features);
    std::vector<int64_t> shape = {1};
    shape.insert(shape.end(), f.sample_shape.begin(), f.sample_shape.end());
    c10::InferenceMode inference;
    const torch::Tensor p = torch::softmax(
        reference.forward(torch::from_blob(features.scalograms.data.data(), shape)), 1);
    for (int c = 0; c < kNumAffordances; ++c) {
      EXPECT_FLOAT_EQ(unit.probabilities()[static_cast<size_t>(c)], p[0][c].item<float>());
    }
    EXPECT_EQ(unit.filter().state(), p.argmax(1).item<int64_t>());
  }
  EXPECT_EQ(estimated, 5);
}

// A smoothing filter after a few estimates: a step without samples must leave even its
// smoothed probabilities where they were.
TEST(Perception, AStepWithoutSamplesHoldsAndARestartWarmsUpAgain) {
  const Fixture f;
  Perception unit(f.config, f.net(), kRateHz, f.geometry, OnlineFilterConfig{0.5, 0.0});
  const int64_t whole = complete_history_samples(f.config.signals, kRateHz);
  int64_t k = 0;
  int64_t estimated = 0;
  for (; estimated < 8; ++k) {  // the newest frames differ from the first estimate's
    const std::vector<float> x = step_samples(f.geometry, k);
    estimated += unit.step(x.data(), kStepSamples, 0.02 * static_cast<double>(k)) ==
                 PerceptionStep::kEstimated;
  }
  EXPECT_GE(k * kStepSamples, whole);
  const auto before = unit.probabilities();
  const auto smoothed = unit.filter().smoothed();
  const int state = unit.filter().state();
  EXPECT_NE(smoothed[0], static_cast<double>(before[0]));  // a later update would move it
  EXPECT_EQ(unit.step(nullptr, 0, 0.02 * static_cast<double>(k)), PerceptionStep::kNoSamples);
  EXPECT_EQ(unit.probabilities(), before);
  EXPECT_EQ(unit.filter().smoothed(), smoothed);
  EXPECT_EQ(unit.filter().state(), state);

  unit.restart();
  EXPECT_EQ(unit.probabilities(), (std::array<float, kNumAffordances>{}));
  EXPECT_EQ(unit.filter().state(), static_cast<int>(Affordance::kNoContact));
  const std::vector<float> x = step_samples(f.geometry, k);
  EXPECT_EQ(unit.step(x.data(), kStepSamples, 0.02 * static_cast<double>(k)),
            PerceptionStep::kWarmingUp);
}

}  // namespace
}  // namespace craft::estimator
