#include "estimator/perception.h"

#include <torch/torch.h>

#include <cmath>
#include <utility>

namespace craft::estimator {

Perception::Perception(const EstimatorConfig& config, EstimatorNet net, double tactile_rate_hz,
                       const TactileGeometry& geometry, const OnlineFilterConfig& filter)
    : config_(config),
      geometry_(geometry),
      net_(std::move(net)),
      stream_(config.signals, tactile_rate_hz, geometry),
      complete_history_samples_(complete_history_samples(config.signals, tactile_rate_hz)),
      filter_(filter) {
  net_.module->eval();  // dropout off: the same input gives the same estimate
  input_shape_ = {1};
  input_shape_.insert(input_shape_.end(), net_.sample_shape.begin(), net_.sample_shape.end());
}

void Perception::restart() {
  stream_.reset();
  filter_.reset();
  probabilities_ = {};
}

bool Perception::estimate() {
  const NdArray<float>& x =
      net_.input == EstimatorInput::kScalograms ? features_.scalograms : features_.bandpassed;
  c10::InferenceMode inference;
  const torch::Tensor probs =
      torch::softmax(net_.forward(torch::from_blob(const_cast<float*>(x.data.data()), input_shape_,
                                                   torch::kFloat)),
                     1);
  const float* p = probs.data_ptr<float>();
  for (int k = 0; k < kNumAffordances; ++k) {
    if (!std::isfinite(p[k])) return false;
  }
  for (int k = 0; k < kNumAffordances; ++k) probabilities_[static_cast<size_t>(k)] = p[k];
  return true;
}

PerceptionStep Perception::step(const float* samples, int64_t n, double time_s) {
  if (n == 0) return PerceptionStep::kNoSamples;
  stream_.push(samples, n);
  stream_.outputs(features_);
  // The network was trained on whole histories only; a partial one (after a restart) is out of
  // its distribution and reads as spurious failures.
  if (stream_.samples_seen() < complete_history_samples_) return PerceptionStep::kWarmingUp;
  if (!estimate()) return PerceptionStep::kNonFiniteOutput;
  filter_.update(probabilities_, time_s);
  return PerceptionStep::kEstimated;
}

}  // namespace craft::estimator
