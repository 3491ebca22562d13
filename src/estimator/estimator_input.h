#pragma once
// What the estimator networks read per control step: the RA1/RA2 scalogram stack or the
// band-passed series of the skin's channel groups (signals/tactile.h), and when that input is
// complete.
// Shared by the datasets that train them and the runtime that streams them.

#include <cstdint>
#include <string>
#include <vector>

#include "signals/tactile.h"

namespace craft::estimator {

enum class EstimatorInput { kScalograms, kBandpassed };

/// A set of samples, row-major: sample i is data[i * sample_size() ...].
struct EstimatorSamples {
  /// [C, F, W] scalogram stack (C = G channel groups x 2 bands x frames) or [C, L] band-passed
  /// series (C = G x 2 bands); G follows the skin and the signals config (signals/tactile.h).
  std::vector<int64_t> sample_shape;
  std::vector<float> data;
  std::vector<uint8_t> labels;
  std::vector<int32_t> episode;  ///< index into episode_names
  std::vector<int32_t> step;     ///< control step in its episode
  std::vector<std::string> episode_names;

  int64_t size() const { return static_cast<int64_t>(labels.size()); }
  int64_t sample_size() const;
  const float* sample(int64_t i) const { return data.data() + i * sample_size(); }
  std::vector<int64_t> label_counts() const;
};

/// Tactile samples a sensor at `tactile_rate_hz` must have delivered before both estimators'
/// inputs (scalogram stack and band-passed history) are complete. Before that the streaming
/// input is partly zero-filled, unlike anything the networks were trained on, so the online
/// path gives no estimate (the runtime, online evaluation).
int64_t complete_history_samples(const signals::TactileTransformConfig& config,
                                 double tactile_rate_hz);

/// The per-sample shape the transform produces for a skin at `tactile_rate_hz`. Error, naming
/// `source`, when the signals config does not fit the rate or the skin.
std::vector<int64_t> estimator_sample_shape(const signals::TactileTransformConfig& config,
                                            double tactile_rate_hz, const TactileGeometry& geometry,
                                            EstimatorInput input, const std::string& source = "");

}  // namespace craft::estimator
