#include "signals/transform_core.h"

#include <algorithm>
#include <cmath>

namespace craft::signals::detail {

namespace {

KdeGrid sa_grid(const TactileTransformConfig& c) {
  KdeGrid g;
  g.height = c.sa_height;
  g.width = c.sa_width;
  g.xmin_mm = c.sa_extent_mm[0];
  g.xmax_mm = c.sa_extent_mm[1];
  g.ymin_mm = c.sa_extent_mm[2];
  g.ymax_mm = c.sa_extent_mm[3];
  g.sigma_mm = c.sa_sigma_mm;
  return g;
}

}  // namespace

ChannelPlan::ChannelPlan(const TactileTransformConfig& c, const TactileGeometry& g)
    : axes(g.axes), taxels(g.sensors * g.taxels), sa_normal(c.sa_source == SaSource::kNormal) {
  const bool by_axis = c.ra_source == RaSource::kAxes;
  const bool per_axis = by_axis && c.ra_axes == AxisPooling::kPerAxis;
  const bool pooled = c.sensors == SensorPooling::kPooled;
  groups.resize(static_cast<size_t>(c.ra_groups(g)));
  images.resize(static_cast<size_t>(c.sa_images(g)));
  for (int64_t s = 0; s < g.sensors; ++s) {
    const int64_t set = pooled ? 0 : s;
    for (int64_t m = 0; m < g.taxels; ++m) {
      const int64_t taxel = s * g.taxels + m;
      images[static_cast<size_t>(set)].push_back(taxel);
      for (int axis = by_axis ? 0 : -1; axis < (by_axis ? 3 : 0); ++axis) {
        const int64_t group = per_axis ? set * 3 + axis : set;
        groups[static_cast<size_t>(group)].push_back(static_cast<int64_t>(ra_taxel.size()));
        ra_taxel.push_back(taxel);
        ra_axis.push_back(axis);
      }
    }
  }
}

TransformCore::TransformCore(const TactileTransformConfig& config, const TactileGeometry& geometry)
    : config_(config),
      plan_(config, geometry),
      ks_(config.frame_samples()),
      lw_(config.cwt_window_samples()),
      f_(config.image_height),
      w_(config.image_width) {
  const NdArray<float> layout = sa_layout_mm(geometry, config);
  for (const auto& taxels : plan_.images) {
    std::vector<float> positions;
    for (const int64_t t : taxels) {
      positions.push_back(layout.data[static_cast<size_t>(2 * t)]);
      positions.push_back(layout.data[static_cast<size_t>(2 * t + 1)]);
    }
    imagers_.emplace_back(positions, sa_grid(config));
  }
  const int64_t hop = ks_ / w_;
  CwtColumns columns;
  columns.offset = static_cast<double>(lw_ - ks_) + 0.5 * static_cast<double>(hop - 1);
  columns.hop = hop;
  columns.count = w_;
  for (int band = 0; band < kTactileBands; ++band) {
    CwtSpec spec{config.tactile_rate_hz, band == 0 ? config.ra1_low_hz : config.ra2_low_hz,
                 band == 0 ? config.ra1_high_hz : config.ra2_high_hz, config.num_scales,
                 config.omega0};
    cwt_.emplace_back(spec, lw_, columns);
    sos_.push_back(butter_bandpass(config.bandpass_order, spec.fmin_hz, spec.fmax_hz,
                                   config.tactile_rate_hz,
                                   band == 0 ? "tactile.ra1" : "tactile.ra2"));
  }
  window_.resize(static_cast<size_t>(lw_));
  mag_.resize(static_cast<size_t>(config.num_scales * w_));
  agg_.resize(mag_.size());
  const float zero = 0.0f;
  zero_value_ =
      config.normalization == ScalogramNormalization::kPerFrame
          ? 0.0f
          : static_cast<float>((std::log1p(zero) - config.scalogram_mean) / config.scalogram_std);
}

/// One frame: windows[r] points at lw_ samples of RA series r, the last `valid` of which are
/// real (the rest zero). out: [G groups][2 bands][F][W].
void TransformCore::frame(const float* const* windows, int64_t valid, float* out) {
  const int64_t s = config_.num_scales;
  for (int64_t g = 0; g < groups(); ++g) {
    const auto& members = plan_.groups[static_cast<size_t>(g)];
    for (int band = 0; band < kTactileBands; ++band) {
      std::fill(agg_.begin(), agg_.end(), 0.0f);
      for (size_t i = 0; i < members.size(); ++i) {
        const float* x = windows[members[i]];
        // Remove the window's mean (its real samples only), so the jump from the zero
        // extension to the field's DC level does not leak into the scalogram.
        double sum = 0;
        for (int64_t j = lw_ - valid; j < lw_; ++j) sum += x[j];
        const auto mean = static_cast<float>(valid > 0 ? sum / static_cast<double>(valid) : 0.0);
        std::fill(window_.begin(), window_.end(), 0.0f);
        for (int64_t j = lw_ - valid; j < lw_; ++j) window_[static_cast<size_t>(j)] = x[j] - mean;
        cwt_[static_cast<size_t>(band)].magnitude(window_.data(), mag_.data());
        accumulate(i == 0);
      }
      finish_aggregate(static_cast<float>(members.size()));
      float* dst = out + (g * kTactileBands + band) * f_ * w_;
      resample_rows(agg_.data(), s, dst);
      compress(dst);
    }
  }
}

/// SA images from the taxels' values v[S * M] (recent mean minus baseline), into out[I][H][W].
/// `scratch` holds one image's values; the online path keeps it, so a step allocates nothing
/// (the offline path reads from several threads, so the core itself holds no scratch).
void TransformCore::sa(const double* v, float* out, std::vector<float>& scratch) const {
  const int64_t hw = int64_t{config_.sa_height} * config_.sa_width;
  for (size_t i = 0; i < plan_.images.size(); ++i) {
    scratch.clear();
    for (const int64_t t : plan_.images[i]) scratch.push_back(static_cast<float>(v[t]));
    imagers_[i].image(scratch.data(), out + static_cast<int64_t>(i) * hw);
  }
}

void TransformCore::accumulate(bool first) {
  const Aggregation how = config_.aggregation;
  if (how == Aggregation::kMean) {
    for (size_t i = 0; i < agg_.size(); ++i) agg_[i] += mag_[i];
  } else if (how == Aggregation::kRms) {
    for (size_t i = 0; i < agg_.size(); ++i) agg_[i] += mag_[i] * mag_[i];
  } else {
    for (size_t i = 0; i < agg_.size(); ++i) agg_[i] = first ? mag_[i] : std::max(agg_[i], mag_[i]);
  }
}

void TransformCore::finish_aggregate(float members) {
  const Aggregation how = config_.aggregation;
  if (how == Aggregation::kMean) {
    for (float& a : agg_) a /= members;
  } else if (how == Aggregation::kRms) {
    for (float& a : agg_) a = std::sqrt(a / members);
  }
}

/// [S, W] -> [F, W], linear along frequency with the end rows aligned.
void TransformCore::resample_rows(const float* src, int64_t s, float* dst) const {
  if (s == f_) {
    std::memcpy(dst, src, static_cast<size_t>(s * w_) * sizeof(float));
    return;
  }
  for (int64_t r = 0; r < f_; ++r) {
    const double pos =
        f_ == 1 ? 0.0
                : static_cast<double>(r) * static_cast<double>(s - 1) / static_cast<double>(f_ - 1);
    const auto i0 = std::min<int64_t>(static_cast<int64_t>(pos), s - 1);
    const int64_t i1 = std::min<int64_t>(i0 + 1, s - 1);
    const auto t = static_cast<float>(pos - static_cast<double>(i0));
    for (int64_t c = 0; c < w_; ++c) {
      dst[r * w_ + c] = (1.0f - t) * src[i0 * w_ + c] + t * src[i1 * w_ + c];
    }
  }
}

void TransformCore::compress(float* img) const {
  const int64_t n = f_ * w_;
  const auto inv_ref = static_cast<float>(1.0 / config_.scalogram_log_ref);
  for (int64_t i = 0; i < n; ++i) img[i] = std::log1p(img[i] * inv_ref);
  if (config_.normalization == ScalogramNormalization::kFixed) {
    const auto mean = static_cast<float>(config_.scalogram_mean);
    const auto inv_std = static_cast<float>(1.0 / config_.scalogram_std);
    for (int64_t i = 0; i < n; ++i) img[i] = (img[i] - mean) * inv_std;
  } else {
    double sum = 0, sum2 = 0;
    for (int64_t i = 0; i < n; ++i) {
      sum += img[i];
      sum2 += static_cast<double>(img[i]) * img[i];
    }
    const double mean = sum / static_cast<double>(n);
    const double var = std::max(0.0, sum2 / static_cast<double>(n) - mean * mean);
    const auto inv_std = static_cast<float>(1.0 / std::max(std::sqrt(var), 1e-6));
    for (int64_t i = 0; i < n; ++i) img[i] = (img[i] - static_cast<float>(mean)) * inv_std;
  }
}

void allocate(const TransformCore& core, const TactileTransformConfig& c, TactileStepOutput& out) {
  const int64_t groups = core.groups();
  const auto images = static_cast<int64_t>(core.plan().images.size());
  const std::vector<int64_t> scal = {groups * kTactileBands * c.num_frames, c.image_height,
                                     c.image_width};
  const std::vector<int64_t> band = {groups, kTactileBands, c.series_points()};
  const std::vector<int64_t> sa = {images, c.sa_height, c.sa_width};
  if (out.scalograms.shape != scal) out.scalograms = NdArray<float>(scal);
  if (out.bandpassed.shape != band) out.bandpassed = NdArray<float>(band);
  if (out.sa_images.shape != sa) out.sa_images = NdArray<float>(sa);
}

/// One group and band's series into `dst`: the `have` latest samples at `src`, zeros before
/// them, as `hist` values, or resampled linearly to `points` (series_length) through `scratch`.
void write_series(const float* src, int64_t have, int64_t hist, int64_t points,
                  std::vector<float>& scratch, float* dst) {
  float* whole = points == hist ? dst : scratch.data();
  std::fill(whole, whole + (hist - have), 0.0f);
  std::memcpy(whole + (hist - have), src, static_cast<size_t>(have) * sizeof(float));
  if (points == hist) return;
  const double step =
      points > 1 ? static_cast<double>(hist - 1) / static_cast<double>(points - 1) : 0.0;
  for (int64_t j = 0; j < points; ++j) {
    // The last point is the newest sample itself; one point is that sample alone.
    const double x = points > 1 ? static_cast<double>(j) * step : static_cast<double>(hist - 1);
    const auto i = std::min(static_cast<int64_t>(x), hist - 1);
    const double frac = x - static_cast<double>(i);
    const float next = i + 1 < hist ? whole[i + 1] : whole[i];
    dst[j] = static_cast<float>(whole[i] * (1.0 - frac) + next * frac);
  }
}

/// The config resolved at the rate and checked against the skin, naming `source`.
TactileTransformConfig resolved_for(const TactileTransformConfig& config, double rate_hz,
                                    const TactileGeometry& geometry, const std::string& source) {
  TactileTransformConfig c = config.resolved(rate_hz, source);
  c.validate_for(geometry, source);
  return c;
}

}  // namespace craft::signals::detail
