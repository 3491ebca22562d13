#include "estimator/estimator_input.h"

#include <algorithm>

#include "core/ndarray.h"
#include "domain/episode.h"

namespace craft::estimator {

int64_t EstimatorSamples::sample_size() const {
  return NdArray<float>::count(sample_shape);
}

std::vector<int64_t> EstimatorSamples::label_counts() const {
  std::vector<int64_t> counts(kNumAffordances, 0);
  for (const uint8_t l : labels) ++counts[l];
  return counts;
}

int64_t complete_history_samples(const signals::TactileTransformConfig& config,
                                 double tactile_rate_hz) {
  const auto c = config.resolved(tactile_rate_hz);
  return std::max(c.frame_samples() + (c.num_frames - 1) * c.frame_hop_samples(),
                  c.history_samples());
}

std::vector<int64_t> estimator_sample_shape(const signals::TactileTransformConfig& config,
                                            double tactile_rate_hz, const TactileGeometry& geometry,
                                            EstimatorInput input, const std::string& source) {
  const auto c = config.resolved(tactile_rate_hz, source);
  c.validate_for(geometry, source);
  if (input == EstimatorInput::kScalograms) {
    return {c.scalogram_channels(geometry), c.image_height, c.image_width};
  }
  return {c.ra_groups(geometry) * signals::kTactileBands, c.series_points()};
}

}  // namespace craft::estimator
