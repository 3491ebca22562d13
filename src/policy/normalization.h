#pragma once
// ACT's normalisation (act/utils.py get_norm_stats): mean and unbiased std over every frame of
// every episode, std clipped to >= 0.01; (x - mean) / std on the way in, a * std + mean on the
// way out. Images: /255, then ImageNet mean/std, after resizing to the network's input size.
// Torch-free: the statistics are plain numbers, saved with the checkpoint (as buffers of the
// policy's normaliser) and in the run folder.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/config.h"
#include "models/act_options.h"

namespace craft::policy {

inline constexpr double kMinStd = 0.01;  ///< ACT's clip
inline constexpr std::array<float, 3> kImageNetMean{0.485f, 0.456f, 0.406f};
inline constexpr std::array<float, 3> kImageNetStd{0.229f, 0.224f, 0.225f};

/// Per-dimension statistics of one quantity.
struct FeatureStats {
  std::vector<double> mean;
  std::vector<double> std;
  int64_t size() const { return static_cast<int64_t>(mean.size()); }
};

struct NormStats {
  FeatureStats qpos;    ///< [qpos_dim]
  FeatureStats qvel;    ///< [qvel_dim] (empty when unused)
  FeatureStats action;  ///< [action_dim]
  FeatureStats sa;      ///< [sa_sensors]: one mean/std per sensor over all its pixels
};

/// Accumulates mean and unbiased std of rows of a fixed width, in double (Welford/Chan).
class StatsAccumulator {
 public:
  explicit StatsAccumulator(int64_t width = 0);
  /// `rows` rows of `width()` values, row-major.
  void add(const float* data, int64_t rows);
  int64_t width() const { return width_; }
  int64_t count() const { return count_; }
  /// Error when fewer than two rows were added (`what` names the quantity).
  FeatureStats finish(const std::string& what) const;

 private:
  int64_t width_ = 0;
  int64_t count_ = 0;
  std::vector<double> mean_;
  std::vector<double> m2_;
};

Json to_json(const FeatureStats& stats);
Json to_json(const NormStats& stats);
/// `source` names the file in messages.
NormStats norm_stats_from_json(const Json& json, const std::string& source);

/// Cuts `crop` out of an RGB uint8 image [h0, w0, 3] and resizes it to [h, w, 3] (OpenCV
/// INTER_AREA when shrinking, bilinear otherwise), the same function at training and inference.
/// Crop edges are rounded to whole pixels. Same size: a copy.
void resize_rgb(const uint8_t* src, int64_t h0, int64_t w0, uint8_t* dst, int64_t h, int64_t w,
                const models::ImageCrop& crop = {});

}  // namespace craft::policy
