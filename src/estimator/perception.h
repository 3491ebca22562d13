#pragma once
// The affordance estimator online (paper Sec. 2.4), one control step at a time: the streaming
// tactile transform, the network, the warm-up and the EMA + duration filter. The robot runtime
// runs one per bundle, around the sensors' health that it keeps itself.

#include <array>
#include <cstdint>
#include <vector>

#include "domain/episode.h"
#include "estimator/estimator_config.h"
#include "estimator/estimator_model.h"
#include "estimator/online_filter.h"
#include "signals/tactile.h"

namespace craft::estimator {

/// What one step of perception did.
enum class PerceptionStep {
  kEstimated,        ///< the network ran and the filter took its probabilities
  kNoSamples,        ///< none arrived: the filter holds
  kWarmingUp,        ///< the history is not whole yet: no estimate
  kNonFiniteOutput,  ///< the network's output was not finite: the filter holds
};

class Perception {
 public:
  /// `net` runs `config`'s model on its transform's samples of `geometry` at tactile_rate_hz;
  /// `filter` is the bundle's (which may differ from the config's "online").
  Perception(const EstimatorConfig& config, EstimatorNet net, double tactile_rate_hz,
             const TactileGeometry& geometry, const OnlineFilterConfig& filter);

  /// One control step at time_s with its n new samples [n, S, M(, 3)], all finite.
  PerceptionStep step(const float* samples, int64_t n, double time_s);
  /// Clears the tactile history, the estimate and the filter (z back to no-contact).
  void restart();

  const AffordanceFilter& filter() const { return filter_; }
  /// The transform's outputs after the newest samples.
  const signals::TactileStepOutput& features() const { return features_; }
  /// The newest estimate's probabilities (zero before the first).
  const std::array<float, kNumAffordances>& probabilities() const { return probabilities_; }
  const EstimatorConfig& config() const { return config_; }
  const TactileGeometry& geometry() const { return geometry_; }

 private:
  /// Runs the network on features_; false when its output is not finite.
  bool estimate();

  EstimatorConfig config_;
  TactileGeometry geometry_;
  EstimatorNet net_;
  signals::TactileStream stream_;
  signals::TactileStepOutput features_;
  std::vector<int64_t> input_shape_;      ///< [1, sample...]
  int64_t complete_history_samples_ = 0;  ///< samples before the network's input is whole
  AffordanceFilter filter_;
  std::array<float, kNumAffordances> probabilities_{};
};

}  // namespace craft::estimator
