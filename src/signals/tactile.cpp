#include "signals/tactile.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/error.h"
#include "signals/butterworth.h"
#include "signals/checks.h"
#include "signals/cwt.h"
#include "signals/kde.h"

namespace craft::signals {

namespace {

using detail::num;

[[noreturn]] void bad(const std::string& source, const std::string& field,
                      const std::string& expected, const std::string& found) {
  config_value_error(source, "tactile." + field, expected, found);
}

int64_t round_samples(double seconds, double rate) {
  return static_cast<int64_t>(std::llround(seconds * rate));
}

void check_band(const std::string& source, const char* name, double lo, double hi, double rate) {
  const std::string low_key = std::string(name) + "_low_hz";
  const std::string high_key = std::string(name) + "_high_hz";
  if (!(lo > 0)) bad(source, low_key, "a band edge > 0 Hz", num(lo));
  if (!(lo < hi)) bad(source, low_key, "a band edge below " + high_key + "=" + num(hi), num(lo));
  if (rate > 0 && !(hi < rate / 2)) {
    std::string band = name;
    std::transform(band.begin(), band.end(), band.begin(), ::toupper);
    bad(source, high_key,
        "the " + band + " band (" + num(lo) + "-" + num(hi) + " Hz) to end below Nyquist at the " +
            num(rate) + " Hz tactile rate: the highest valid edge is just under " + num(rate / 2) +
            " Hz (docs/signals.md recommends bands per rate)",
        num(hi) + " Hz");
  }
}

}  // namespace

void TactileTransformConfig::validate(const std::string& source) const {
  if (!(tactile_rate_hz >= 0) || !std::isfinite(tactile_rate_hz)) {
    bad(source, "tactile_rate_hz", "a positive rate (or 0: the data's own rate)",
        num(tactile_rate_hz));
  }
  const double rate = tactile_rate_hz;
  check_band(source, "ra1", ra1_low_hz, ra1_high_hz, rate);
  check_band(source, "ra2", ra2_low_hz, ra2_high_hz, rate);
  if (num_scales < 1) bad(source, "num_scales", "an integer >= 1", num(num_scales));
  if (!(omega0 > 0)) bad(source, "omega0", "a value > 0", num(omega0));
  if (!(frame_length_s > 0)) bad(source, "frame_length_s", "a length > 0 s", num(frame_length_s));
  if (!(frame_hop_s >= 0))
    bad(source, "frame_hop_s", "a hop >= 0 s (0: no overlap)", num(frame_hop_s));
  if (num_frames < 1) bad(source, "num_frames", "an integer >= 1", num(num_frames));
  if (image_height < 1) bad(source, "image_height", "an integer >= 1", num(image_height));
  if (image_width < 1) bad(source, "image_width", "an integer >= 1", num(image_width));
  if (!(scalogram_log_ref > 0))
    bad(source, "scalogram_log_ref", "a value > 0", num(scalogram_log_ref));
  if (!std::isfinite(scalogram_mean))
    bad(source, "scalogram_mean", "a finite value", num(scalogram_mean));
  if (!(scalogram_std > 0)) bad(source, "scalogram_std", "a value > 0", num(scalogram_std));
  if (bandpass_order < 1) bad(source, "bandpass_order", "an integer >= 1", num(bandpass_order));
  if (series_length < 0) {
    bad(source, "series_length", "an integer >= 0 (0: every sample of the history)",
        num(series_length));
  }
  if (sa_height < 1) bad(source, "sa_height", "an integer >= 1", num(sa_height));
  if (sa_width < 1) bad(source, "sa_width", "an integer >= 1", num(sa_width));
  if (sa_extent_mm.size() != 4) {
    bad(source, "sa_extent_mm", "4 numbers [xmin, xmax, ymin, ymax]",
        std::to_string(sa_extent_mm.size()) + " numbers");
  }
  if (!(sa_extent_mm[0] < sa_extent_mm[1])) {
    bad(source, "sa_extent_mm", "xmin < xmax",
        num(sa_extent_mm[0]) + " >= " + num(sa_extent_mm[1]));
  }
  if (!(sa_extent_mm[2] < sa_extent_mm[3])) {
    bad(source, "sa_extent_mm", "ymin < ymax",
        num(sa_extent_mm[2]) + " >= " + num(sa_extent_mm[3]));
  }
  if (!(sa_sigma_mm > 0)) bad(source, "sa_sigma_mm", "a width > 0 mm", num(sa_sigma_mm));
  if (!(sa_window_s > 0)) bad(source, "sa_window_s", "a length > 0 s", num(sa_window_s));
  if (!(baseline_window_s > 0)) {
    bad(source, "baseline_window_s", "a length > 0 s", num(baseline_window_s));
  }
  if (!(cwt_window_s >= frame_length_s)) {
    bad(source, "cwt_window_s", "a window >= frame_length_s=" + num(frame_length_s),
        num(cwt_window_s));
  }
  if (rate > 0) {
    for (int band = 0; band < kTactileBands; ++band) {
      CwtSpec spec{rate, band == 0 ? ra1_low_hz : ra2_low_hz, band == 0 ? ra1_high_hz : ra2_high_hz,
                   num_scales, omega0};
      const int64_t need = cwt_min_window_samples(spec);
      if (cwt_window_samples() < need) {
        bad(source, "cwt_window_s",
            "a window of at least " + std::to_string(need) + " samples (" + num(need / rate) +
                " s: 2 * scale of the " + num(spec.fmin_hz) + " Hz wavelet at " + num(rate) +
                " Hz)",
            num(cwt_window_s) + " s (" + std::to_string(cwt_window_samples()) + " samples)");
      }
    }
  }
}

RaBands bands_for_rate(double rate_hz, const TactileTransformConfig& config) {
  RaBands b;
  b.ra2_high_hz = std::floor(0.45 * rate_hz);
  b.ra2_low_hz = std::round(0.4 * b.ra2_high_hz);
  b.ra1_high_hz = std::round(0.5 * b.ra2_high_hz);
  const double resolvable_hz = std::ceil(config.omega0 / (M_PI * config.cwt_window_s));
  b.ra1_low_hz = std::max(config.ra1_low_hz, resolvable_hz);
  if (b.ra1_low_hz >= b.ra1_high_hz) b.ra1_low_hz = std::max(1.0, std::floor(b.ra1_high_hz / 3));
  return b;
}

std::string RaBands::settings(const std::string& prefix) const {
  return prefix + "ra1_low_hz=" + num(ra1_low_hz) + " " + prefix +
         "ra1_high_hz=" + num(ra1_high_hz) + " " + prefix + "ra2_low_hz=" + num(ra2_low_hz) + " " +
         prefix + "ra2_high_hz=" + num(ra2_high_hz);
}

TactileTransformConfig TactileTransformConfig::resolved(double source_rate_hz,
                                                        const std::string& source) const {
  if (!(tactile_rate_hz >= 0) || !std::isfinite(tactile_rate_hz)) {
    bad(source, "tactile_rate_hz", "a positive rate (or 0: the data's own rate)",
        num(tactile_rate_hz));
  }
  if (!(source_rate_hz > 0) || !std::isfinite(source_rate_hz)) {
    bad(source, "tactile_rate_hz", "a positive tactile rate from the data", num(source_rate_hz));
  }
  if (tactile_rate_hz > 0 && std::abs(tactile_rate_hz - source_rate_hz) > 1e-9 * source_rate_hz) {
    bad(source, "tactile_rate_hz", "the data's rate " + num(source_rate_hz) + " Hz (or 0)",
        num(tactile_rate_hz));
  }
  TactileTransformConfig out = *this;
  out.tactile_rate_hz = source_rate_hz;
  out.validate(source);
  return out;
}

int64_t TactileTransformConfig::frame_samples() const {
  // The column hop k_s / W must suit the CWT's folded FFT, so the frame is the nearest such
  // multiple of W rather than a constraint the user has to meet.
  return nearest_fft_smooth(frame_length_s * tactile_rate_hz / image_width) * image_width;
}

int64_t TactileTransformConfig::frame_hop_samples() const {
  if (frame_hop_s == 0) return frame_samples();
  return std::max<int64_t>(1, round_samples(frame_hop_s, tactile_rate_hz));
}

int64_t TactileTransformConfig::cwt_window_samples() const {
  return std::max(frame_samples(), round_samples(cwt_window_s, tactile_rate_hz));
}

int64_t TactileTransformConfig::history_samples() const {
  return num_frames * frame_samples();
}

int64_t TactileTransformConfig::series_points() const {
  return series_length > 0 ? series_length : history_samples();
}

int64_t TactileTransformConfig::baseline_samples() const {
  return std::max<int64_t>(1, round_samples(baseline_window_s, tactile_rate_hz));
}

int64_t TactileTransformConfig::sa_window_samples() const {
  return std::max<int64_t>(1, round_samples(sa_window_s, tactile_rate_hz));
}

void TactileTransformConfig::validate_for(const TactileGeometry& g,
                                          const std::string& source) const {
  const std::string skin = " (the skin is " + g.text() + ")";
  if (g.axes != 3 && ra_source == RaSource::kAxes) {
    bad(source, "ra_source", "\"magnitude\" for a skin of 1 axis" + skin, "\"axes\"");
  }
  if (g.axes != 3 && sa_source == SaSource::kNormal) {
    bad(source, "sa_source", "\"magnitude\" for a skin of 1 axis" + skin, "\"normal\"");
  }
  const auto taxels = static_cast<size_t>(g.taxels);
  if (!sa_layout_mm.empty() && sa_layout_mm.size() != 2 * taxels) {
    bad(source, "sa_layout_mm",
        std::to_string(2 * taxels) + " numbers (x, y per taxel) or []" + skin,
        std::to_string(sa_layout_mm.size()) + " numbers");
  }
  if (!baseline_ut.empty() && baseline_ut.size() != static_cast<size_t>(g.sensors) * taxels) {
    bad(source, "baseline_ut",
        std::to_string(g.sensors * g.taxels) + " calibration values (sensor-major [" +
            std::to_string(g.sensors) + ", " + std::to_string(g.taxels) + "]) or []" + skin,
        std::to_string(baseline_ut.size()) + " values");
  }
}

int64_t TactileTransformConfig::ra_groups(const TactileGeometry& g) const {
  const int64_t per_set = ra_source == RaSource::kAxes && ra_axes == AxisPooling::kPerAxis ? 3 : 1;
  return (sensors == SensorPooling::kPooled ? 1 : g.sensors) * per_set;
}

int64_t TactileTransformConfig::scalogram_channels(const TactileGeometry& g) const {
  return ra_groups(g) * kTactileBands * num_frames;
}

int64_t TactileTransformConfig::sa_images(const TactileGeometry& g) const {
  return sensors == SensorPooling::kPooled ? 1 : g.sensors;
}

std::vector<std::string> TactileTransformConfig::sa_image_names(const TactileGeometry& g) const {
  if (sensors == SensorPooling::kPooled) return {"all sensors"};
  return g.names;
}

std::vector<std::string> TactileTransformConfig::ra_group_names(const TactileGeometry& g) const {
  std::vector<std::string> names;
  for (const std::string& set : sa_image_names(g)) {
    if (ra_source == RaSource::kMagnitude) {
      names.push_back(set);
    } else if (ra_axes == AxisPooling::kAcrossAxes) {
      names.push_back(set + " xyz");
    } else {
      for (const char* axis : {" x", " y", " z"}) names.push_back(set + axis);
    }
  }
  return names;
}

NdArray<float> sa_layout_mm(const TactileGeometry& g, const TactileTransformConfig& config) {
  NdArray<float> layout({g.sensors, g.taxels, 2});
  if (config.sa_layout_mm.empty()) {
    CRAFT_DEMAND(g.layout_mm.size() == layout.data.size(), "sa_layout_mm: a [S, M, 2] layout");
    layout.data = g.layout_mm;
    return layout;
  }
  for (size_t i = 0; i < layout.data.size(); ++i) {
    layout.data[i] = static_cast<float>(config.sa_layout_mm[i % config.sa_layout_mm.size()]);
  }
  return layout;
}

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

/// Which values of a sample feed what: the RA series (a taxel's magnitude or one of its axes)
/// and the groups whose series are aggregated together, and the SA value of every taxel with
/// the image it belongs to. Both paths derive every sample through it.
struct ChannelPlan {
  int64_t axes = 1;
  int64_t taxels = 0;                        ///< S * M
  std::vector<int64_t> ra_taxel;             ///< [R] the taxel of RA series r
  std::vector<int> ra_axis;                  ///< [R] -1: the magnitude, else the axis
  std::vector<std::vector<int64_t>> groups;  ///< [G] RA series per group
  bool sa_normal = false;                    ///< SA from the z axis instead of the magnitude
  std::vector<std::vector<int64_t>> images;  ///< [I] taxels per SA image

  ChannelPlan(const TactileTransformConfig& c, const TactileGeometry& g)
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

  int64_t ra_series() const { return static_cast<int64_t>(ra_taxel.size()); }
  int64_t values_per_sample() const { return taxels * axes; }

  /// One sample [S, M(, 3)] -> its RA series values ra[R] and SA values sa[S * M].
  void derive(const float* sample, float* ra, float* sa) const {
    for (int64_t t = 0; t < taxels; ++t) {
      const float* v = sample + t * axes;
      const float magnitude = axes == 1 ? v[0] : std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
      sa[t] = sa_normal ? v[2] : magnitude;
      mag_[static_cast<size_t>(t)] = magnitude;
    }
    for (size_t r = 0; r < ra_taxel.size(); ++r) {
      const int axis = ra_axis[r];
      ra[r] = axis < 0 ? mag_[static_cast<size_t>(ra_taxel[r])] : sample[ra_taxel[r] * axes + axis];
    }
  }

 private:
  mutable std::vector<float> mag_ = std::vector<float>(static_cast<size_t>(taxels));
};

/// Everything both paths compute the same way: one scalogram frame from the RA series'
/// windows, the band-pass filters, and the SA images from taxel values. Sharing this object is
/// what makes the offline and online outputs identical.
class TransformCore {
 public:
  TransformCore(const TactileTransformConfig& config, const TactileGeometry& geometry)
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

  const ChannelPlan& plan() const { return plan_; }
  int64_t groups() const { return static_cast<int64_t>(plan_.groups.size()); }
  int64_t frame_floats() const { return groups() * kTactileBands * f_ * w_; }
  float zero_value() const { return zero_value_; }
  const Sos& sos(int band) const { return sos_[static_cast<size_t>(band)]; }

  /// The mean of group g's series in one derived sample ra[R]: what its band-pass filters.
  double group_mean(int64_t g, const float* ra) const {
    const auto& members = plan_.groups[static_cast<size_t>(g)];
    double mean = 0;
    for (const int64_t r : members) mean += ra[r];
    return mean / static_cast<double>(members.size());
  }

  /// One frame: windows[r] points at lw_ samples of RA series r, the last `valid` of which are
  /// real (the rest zero). out: [G groups][2 bands][F][W].
  void frame(const float* const* windows, int64_t valid, float* out) {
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
  void sa(const double* v, float* out, std::vector<float>& scratch) const {
    const int64_t hw = int64_t{config_.sa_height} * config_.sa_width;
    for (size_t i = 0; i < plan_.images.size(); ++i) {
      scratch.clear();
      for (const int64_t t : plan_.images[i]) scratch.push_back(static_cast<float>(v[t]));
      imagers_[i].image(scratch.data(), out + static_cast<int64_t>(i) * hw);
    }
  }

 private:
  void accumulate(bool first) {
    const Aggregation how = config_.aggregation;
    if (how == Aggregation::kMean) {
      for (size_t i = 0; i < agg_.size(); ++i) agg_[i] += mag_[i];
    } else if (how == Aggregation::kRms) {
      for (size_t i = 0; i < agg_.size(); ++i) agg_[i] += mag_[i] * mag_[i];
    } else {
      for (size_t i = 0; i < agg_.size(); ++i)
        agg_[i] = first ? mag_[i] : std::max(agg_[i], mag_[i]);
    }
  }

  void finish_aggregate(float members) {
    const Aggregation how = config_.aggregation;
    if (how == Aggregation::kMean) {
      for (float& a : agg_) a /= members;
    } else if (how == Aggregation::kRms) {
      for (float& a : agg_) a = std::sqrt(a / members);
    }
  }
  /// [S, W] -> [F, W], linear along frequency with the end rows aligned.
  void resample_rows(const float* src, int64_t s, float* dst) const {
    if (s == f_) {
      std::memcpy(dst, src, static_cast<size_t>(s * w_) * sizeof(float));
      return;
    }
    for (int64_t r = 0; r < f_; ++r) {
      const double pos = f_ == 1 ? 0.0
                                 : static_cast<double>(r) * static_cast<double>(s - 1) /
                                       static_cast<double>(f_ - 1);
      const auto i0 = std::min<int64_t>(static_cast<int64_t>(pos), s - 1);
      const int64_t i1 = std::min<int64_t>(i0 + 1, s - 1);
      const auto t = static_cast<float>(pos - static_cast<double>(i0));
      for (int64_t c = 0; c < w_; ++c) {
        dst[r * w_ + c] = (1.0f - t) * src[i0 * w_ + c] + t * src[i1 * w_ + c];
      }
    }
  }

  void compress(float* img) const {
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

  TactileTransformConfig config_;
  ChannelPlan plan_;
  int64_t ks_, lw_, f_, w_;
  std::vector<Cwt> cwt_;
  std::vector<Sos> sos_;
  std::vector<KdeImager> imagers_;  ///< [I]
  std::vector<float> window_, mag_, agg_;
  float zero_value_ = 0.0f;
};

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

/// Copies the k most recent frames (frame(i) gives frame i's [G][2][F][W] block) into the
/// channel order (group * 2 + band) * k + slot, oldest slot first; missing frames are the
/// normalised zero image.
template <typename FrameAt>
void stack_frames(const TactileTransformConfig& c, int64_t groups, int64_t completed,
                  float zero_value, const FrameAt& frame, float* out) {
  const int64_t k = c.num_frames;
  const int64_t fw = int64_t{c.image_height} * c.image_width;
  for (int64_t slot = 0; slot < k; ++slot) {
    const int64_t index = completed - k + slot;
    for (int64_t gb = 0; gb < groups * kTactileBands; ++gb) {
      float* dst = out + (gb * k + slot) * fw;
      if (index < 0) {
        std::fill(dst, dst + fw, zero_value);
      } else {
        std::memcpy(dst, frame(index) + gb * fw, static_cast<size_t>(fw) * sizeof(float));
      }
    }
  }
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

/// The sample counts that both paths size their rings, windows and frames by.
struct FrameSizes {
  explicit FrameSizes(const TactileTransformConfig& c)
      : ks(c.frame_samples()),
        hop(c.frame_hop_samples()),
        lw(c.cwt_window_samples()),
        hist(c.history_samples()),
        points(c.series_points()),
        base_n(c.baseline_samples()),
        sa_n(c.sa_window_samples()) {}
  int64_t ks;      ///< one frame
  int64_t hop;     ///< between frame ends
  int64_t lw;      ///< the CWT window
  int64_t hist;    ///< the band-passed history
  int64_t points;  ///< the series a step gives (hist, or series_length)
  int64_t base_n;  ///< the baseline window
  int64_t sa_n;    ///< the SA window
};

/// The config resolved at the rate and checked against the skin, naming `source`.
TactileTransformConfig resolved_for(const TactileTransformConfig& config, double rate_hz,
                                    const TactileGeometry& geometry, const std::string& source) {
  TactileTransformConfig c = config.resolved(rate_hz, source);
  c.validate_for(geometry, source);
  return c;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Online path.

struct TactileStream::Impl : FrameSizes {
  TactileTransformConfig config;
  TactileGeometry geometry;
  TransformCore core;
  int64_t cap;       // ring capacity; each series stores 2 * cap (mirrored) for contiguity
  int64_t nra, nsa;  // RA series, SA taxels
  std::vector<float> ra_ring;        // [R][2 * cap]
  std::vector<float> sa_ring;        // [S * M][2 * cap]
  std::vector<double> baseline_sum;  // [S * M]
  std::vector<SosFilter> filters;    // [group * 2 + band]
  std::vector<float> series;         // [G * 2][2 * hist] mirrored ring
  mutable std::vector<float> series_scratch = std::vector<float>(static_cast<size_t>(hist));
  std::vector<float> frames;  // [k][frame_floats] ring
  std::vector<float> ra_now, sa_now;
  // outputs()'s scratch, kept between steps: [S * M] taxel values, one SA image's values.
  mutable std::vector<double> sa_taxel_values;
  mutable std::vector<float> sa_image_values;
  std::vector<const float*> windows;
  int64_t seen = 0;
  int64_t completed = 0;

  Impl(const TactileTransformConfig& c, const TactileGeometry& g)
      : FrameSizes(c),
        config(c),
        geometry(g),
        core(c, g),
        cap(std::max(lw, sa_n) + 1),
        nra(core.plan().ra_series()),
        nsa(core.plan().taxels),
        ra_now(static_cast<size_t>(nra)),
        sa_now(static_cast<size_t>(nsa)),
        windows(static_cast<size_t>(nra)) {
    for (int64_t g = 0; g < core.groups(); ++g) {
      for (int band = 0; band < kTactileBands; ++band) filters.emplace_back(core.sos(band));
    }
    reset();
  }

  void reset() {
    ra_ring.assign(static_cast<size_t>(nra * 2 * cap), 0.0f);
    sa_ring.assign(static_cast<size_t>(nsa * 2 * cap), 0.0f);
    series.assign(static_cast<size_t>(core.groups() * kTactileBands * 2 * hist), 0.0f);
    frames.assign(static_cast<size_t>(config.num_frames * core.frame_floats()), 0.0f);
    baseline_sum.assign(static_cast<size_t>(nsa), 0.0);
    seen = 0;
    completed = 0;
    for (auto& f : filters) f.reset();
  }

  /// The last `count` values of series c of a mirrored ring.
  const float* recent(const std::vector<float>& ring, int64_t c, int64_t count) const {
    return ring.data() + c * 2 * cap + seen % cap + cap - count;
  }

  static void put(std::vector<float>& ring, int64_t c, int64_t cap, int64_t pos, float v) {
    ring[static_cast<size_t>(c * 2 * cap + pos)] = v;
    ring[static_cast<size_t>(c * 2 * cap + pos + cap)] = v;
  }

  void push_one(const float* sample) {
    core.plan().derive(sample, ra_now.data(), sa_now.data());
    const int64_t pos = seen % cap;
    for (int64_t r = 0; r < nra; ++r) put(ra_ring, r, cap, pos, ra_now[static_cast<size_t>(r)]);
    for (int64_t t = 0; t < nsa; ++t) {
      put(sa_ring, t, cap, pos, sa_now[static_cast<size_t>(t)]);
      if (seen < base_n) baseline_sum[static_cast<size_t>(t)] += sa_now[static_cast<size_t>(t)];
    }
    const int64_t spos = seen % hist;
    for (int64_t g = 0; g < core.groups(); ++g) {
      const double mean = core.group_mean(g, ra_now.data());
      for (int band = 0; band < kTactileBands; ++band) {
        const int64_t fb = g * kTactileBands + band;
        SosFilter& filter = filters[static_cast<size_t>(fb)];
        if (seen == 0) filter.reset_steady(mean);
        const auto y = static_cast<float>(filter.process_one(mean));
        float* ring = series.data() + fb * 2 * hist;
        ring[spos] = y;
        ring[spos + hist] = y;
      }
    }
    ++seen;
    if (seen >= ks && (seen - ks) % hop == 0) {
      for (int64_t r = 0; r < nra; ++r) windows[static_cast<size_t>(r)] = recent(ra_ring, r, lw);
      float* slot = frames.data() + (completed % config.num_frames) * core.frame_floats();
      core.frame(windows.data(), std::min(seen, lw), slot);
      ++completed;
    }
  }
};

TactileStream::TactileStream(const TactileTransformConfig& config, double tactile_rate_hz,
                             const TactileGeometry& geometry)
    : impl_(std::make_unique<Impl>(
          resolved_for(config, tactile_rate_hz, geometry, "tactile stream"), geometry)) {}

TactileStream::~TactileStream() = default;
TactileStream::TactileStream(TactileStream&&) noexcept = default;
TactileStream& TactileStream::operator=(TactileStream&&) noexcept = default;

void TactileStream::push(const float* samples, int64_t n) {
  const int64_t width = impl_->core.plan().values_per_sample();
  for (int64_t i = 0; i < n; ++i) impl_->push_one(samples + i * width);
}

void TactileStream::push(const NdArray<float>& samples) {
  if (samples.empty() && samples.data.empty()) return;
  const std::vector<int64_t> expected = impl_->geometry.sample_shape();
  const bool ok = samples.rank() == static_cast<int64_t>(expected.size()) + 1 &&
                  std::equal(expected.begin(), expected.end(), samples.shape.begin() + 1);
  if (!ok) {
    // "[n, 2, 5]": the sample shape behind a free leading count.
    const std::string per_sample = shape_string(expected);
    throw Error("tactile stream: samples: expected [n, " + per_sample.substr(1) + " (" +
                impl_->geometry.text() + "), found " + shape_string(samples.shape));
  }
  push(samples.data.data(), samples.dim(0));
}

namespace {

/// v[t] = the mean of taxel t's last `count` SA values (`recent(t)` points at them) minus its
/// baseline (`baseline(t)`, or the config's calibration).
/// Into v[taxels], which keeps its capacity from step to step.
template <typename Recent, typename Baseline>
void sa_values(const TactileTransformConfig& c, int64_t taxels, int64_t count, const Recent& recent,
               const Baseline& baseline, std::vector<double>& v) {
  v.assign(static_cast<size_t>(taxels), 0.0);
  if (count == 0) return;
  for (int64_t t = 0; t < taxels; ++t) {
    const float* x = recent(t);
    double sum = 0;
    for (int64_t i = 0; i < count; ++i) sum += x[i];
    const double base = c.baseline_ut.empty() ? baseline(t) : c.baseline_ut[static_cast<size_t>(t)];
    v[static_cast<size_t>(t)] = sum / static_cast<double>(count) - base;
  }
}

}  // namespace

void TactileStream::outputs(TactileStepOutput& out) const {
  const Impl& d = *impl_;
  allocate(d.core, d.config, out);
  stack_frames(
      d.config, d.core.groups(), d.completed, d.core.zero_value(),
      [&](int64_t i) {
        return d.frames.data() + (i % d.config.num_frames) * d.core.frame_floats();
      },
      out.scalograms.data.data());
  // Band-passed series: the last hist samples, zeros before the first (or series_length points).
  const int64_t have = std::min(d.seen, d.hist);
  const int64_t pos = d.seen % d.hist;
  for (int64_t fb = 0; fb < d.core.groups() * kTactileBands; ++fb) {
    const float* ring = d.series.data() + fb * 2 * d.hist + pos + d.hist - have;
    write_series(ring, have, d.hist, d.points, d.series_scratch,
                 out.bandpassed.data.data() + fb * d.points);
  }
  // SA: recent mean minus baseline.
  const int64_t n = std::min(d.seen, d.sa_n);
  const int64_t nb = std::min(d.seen, d.base_n);
  sa_values(
      d.config, d.nsa, n, [&](int64_t t) { return d.recent(d.sa_ring, t, n); },
      [&](int64_t t) { return d.baseline_sum[static_cast<size_t>(t)] / static_cast<double>(nb); },
      d.sa_taxel_values);
  d.core.sa(d.sa_taxel_values.data(), out.sa_images.data.data(), d.sa_image_values);
}

TactileStepOutput TactileStream::step(const NdArray<float>& new_samples) {
  push(new_samples);
  TactileStepOutput out;
  outputs(out);
  return out;
}

void TactileStream::reset() {
  impl_->reset();
}
int64_t TactileStream::samples_seen() const {
  return impl_->seen;
}
int64_t TactileStream::frames_completed() const {
  return impl_->completed;
}
const TactileTransformConfig& TactileStream::config() const {
  return impl_->config;
}
const TactileGeometry& TactileStream::geometry() const {
  return impl_->geometry;
}

// ---------------------------------------------------------------------------------------------
// Offline path.

struct TactileEpisodeTransform::Impl : FrameSizes {
  TactileTransformConfig config;
  TactileGeometry geometry;
  TransformCore core;
  std::vector<int64_t> ends;
  int64_t n = 0;
  int64_t nra, nsa;
  std::vector<float> ra;      // [N][R] derived RA series
  std::vector<float> sa;      // [S * M][N] derived SA values
  std::vector<float> frames;  // [num_frames_total][frame_floats]
  std::vector<float> series;  // [G * 2][N]
  mutable std::vector<float> series_scratch = std::vector<float>(static_cast<size_t>(hist));
  std::vector<double> baseline;  // [S * M][min(N, base_n) + 1] running sums of the leading window

  Impl(const Episode& ep, const TactileTransformConfig& c, const TactileGeometry& g)
      : FrameSizes(c),
        config(c),
        geometry(g),
        core(c, g),
        ends(tactile_step_ends(ep)),
        n(ep.num_tactile_samples()),
        nra(core.plan().ra_series()),
        nsa(core.plan().taxels) {
    derive(ep);
    filter_series();
    const int64_t lead = std::min(n, base_n);
    baseline.assign(static_cast<size_t>(nsa * (lead + 1)), 0.0);
    for (int64_t t = 0; t < nsa; ++t) {
      double sum = 0;
      for (int64_t i = 0; i < lead; ++i) {
        sum += sa[static_cast<size_t>(t * n + i)];
        baseline[static_cast<size_t>(t * (lead + 1) + i + 1)] = sum;
      }
    }
    compute_frames();
  }

  void derive(const Episode& ep) {
    ra.resize(static_cast<size_t>(n * nra));
    sa.resize(static_cast<size_t>(n * nsa));
    std::vector<float> sa_now(static_cast<size_t>(nsa));
    const int64_t width = core.plan().values_per_sample();
    for (int64_t i = 0; i < n; ++i) {
      core.plan().derive(ep.tactile.data.data() + i * width, ra.data() + i * nra, sa_now.data());
      for (int64_t t = 0; t < nsa; ++t) sa[static_cast<size_t>(t * n + i)] = sa_now[t];
    }
  }

  /// Band-passed series, exactly as the stream runs its filters.
  void filter_series() {
    series.assign(static_cast<size_t>(core.groups() * kTactileBands * n), 0.0f);
    for (int64_t g = 0; g < core.groups(); ++g) {
      for (int band = 0; band < kTactileBands; ++band) {
        SosFilter filter(core.sos(band));
        float* dst = series.data() + (g * kTactileBands + band) * n;
        for (int64_t i = 0; i < n; ++i) {
          const double mean = core.group_mean(g, ra.data() + i * nra);
          if (i == 0) filter.reset_steady(mean);
          dst[i] = static_cast<float>(filter.process_one(mean));
        }
      }
    }
  }

  /// Frames: end e_i = ks + i * hop <= n.
  void compute_frames() {
    const int64_t total = n >= ks ? (n - ks) / hop + 1 : 0;
    frames.assign(static_cast<size_t>(total * core.frame_floats()), 0.0f);
    std::vector<float> windows_data(static_cast<size_t>(nra * lw));
    std::vector<const float*> windows(static_cast<size_t>(nra));
    for (int64_t i = 0; i < total; ++i) {
      const int64_t end = ks + i * hop;
      const int64_t valid = std::min(end, lw);
      for (int64_t r = 0; r < nra; ++r) {
        float* w = windows_data.data() + r * lw;
        std::fill(w, w + (lw - valid), 0.0f);
        for (int64_t j = 0; j < valid; ++j) {
          w[lw - valid + j] = ra[static_cast<size_t>((end - valid + j) * nra + r)];
        }
        windows[static_cast<size_t>(r)] = w;
      }
      core.frame(windows.data(), valid, frames.data() + i * core.frame_floats());
    }
  }

  double baseline_at(int64_t t, int64_t seen) const {
    const int64_t nb = std::min(seen, base_n);
    return baseline[static_cast<size_t>(t * (std::min(n, base_n) + 1) + nb)] /
           static_cast<double>(nb);
  }
};

TactileEpisodeTransform::TactileEpisodeTransform(const Episode& episode,
                                                 const TactileTransformConfig& config,
                                                 const std::string& source) {
  if (!episode.has_tactile()) {
    throw Error("tactile transform: " + source +
                ": expected tactile data [N, S, M] or [N, S, M, 3], found none");
  }
  const TactileGeometry geometry = tactile_geometry(episode, source);
  impl_ = std::make_unique<Impl>(
      episode, resolved_for(config, episode.tactile_rate_hz, geometry, source), geometry);
}

TactileEpisodeTransform::~TactileEpisodeTransform() = default;
TactileEpisodeTransform::TactileEpisodeTransform(TactileEpisodeTransform&&) noexcept = default;

int64_t TactileEpisodeTransform::num_steps() const {
  return static_cast<int64_t>(impl_->ends.size());
}

const TactileTransformConfig& TactileEpisodeTransform::config() const {
  return impl_->config;
}

const TactileGeometry& TactileEpisodeTransform::geometry() const {
  return impl_->geometry;
}

void TactileEpisodeTransform::step(int64_t t, TactileStepOutput& out) const {
  const Impl& d = *impl_;
  if (t < 0 || t >= num_steps()) {
    throw Error("tactile transform: step: expected 0.." + std::to_string(num_steps() - 1) +
                ", found " + std::to_string(t));
  }
  allocate(d.core, d.config, out);
  const int64_t seen = d.ends[static_cast<size_t>(t)];
  const int64_t completed = seen >= d.ks ? (seen - d.ks) / d.hop + 1 : 0;
  stack_frames(
      d.config, d.core.groups(), completed, d.core.zero_value(),
      [&](int64_t i) { return d.frames.data() + i * d.core.frame_floats(); },
      out.scalograms.data.data());
  const int64_t have = std::min(seen, d.hist);
  for (int64_t fb = 0; fb < d.core.groups() * kTactileBands; ++fb) {
    write_series(d.series.data() + fb * d.n + seen - have, have, d.hist, d.points, d.series_scratch,
                 out.bandpassed.data.data() + fb * d.points);
  }
  const int64_t count = std::min(seen, d.sa_n);
  std::vector<double> v;
  sa_values(
      d.config, d.nsa, count,
      [&](int64_t taxel) { return d.sa.data() + taxel * d.n + seen - count; },
      [&](int64_t taxel) { return d.baseline_at(taxel, seen); }, v);
  std::vector<float> scratch;
  d.core.sa(v.data(), out.sa_images.data.data(), scratch);
}

int64_t TactileEpisodeTransform::num_frames() const {
  return static_cast<int64_t>(impl_->frames.size()) / impl_->core.frame_floats();
}

int64_t TactileEpisodeTransform::frame_end_sample(int64_t i) const {
  return impl_->ks + i * impl_->hop;
}

NdArray<float> TactileEpisodeTransform::frame(int64_t i) const {
  const Impl& d = *impl_;
  if (i < 0 || i >= num_frames()) {
    throw Error("tactile transform: frame: expected 0.." + std::to_string(num_frames() - 1) +
                ", found " + std::to_string(i));
  }
  NdArray<float> out({d.core.groups(), kTactileBands, d.config.image_height, d.config.image_width});
  std::memcpy(out.data.data(), d.frames.data() + i * d.core.frame_floats(),
              out.data.size() * sizeof(float));
  return out;
}

TactileStepOutput TactileEpisodeTransform::step(int64_t t) const {
  TactileStepOutput out;
  step(t, out);
  return out;
}

}  // namespace craft::signals
