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

constexpr int kSensors = kTactileSensors;
constexpr int kMags = kMagnetometersPerSensor;
constexpr int kChannels = kSensors * kMags;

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
  if (!sa_layout_mm.empty() && sa_layout_mm.size() != 2 * kMags) {
    bad(source, "sa_layout_mm", "10 numbers (x, y per magnetometer) or []",
        std::to_string(sa_layout_mm.size()) + " numbers");
  }
  if (!(sa_window_s > 0)) bad(source, "sa_window_s", "a length > 0 s", num(sa_window_s));
  if (!(baseline_window_s > 0)) {
    bad(source, "baseline_window_s", "a length > 0 s", num(baseline_window_s));
  }
  if (!baseline_ut.empty() && baseline_ut.size() != kChannels) {
    bad(source, "baseline_ut", "10 calibration values (sensor-major [2, 5]) or []",
        std::to_string(baseline_ut.size()) + " values");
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

int64_t TactileTransformConfig::baseline_samples() const {
  return std::max<int64_t>(1, round_samples(baseline_window_s, tactile_rate_hz));
}

int64_t TactileTransformConfig::sa_window_samples() const {
  return std::max<int64_t>(1, round_samples(sa_window_s, tactile_rate_hz));
}

int64_t TactileTransformConfig::scalogram_channels() const {
  return int64_t{kSensors} * kTactileBands * num_frames;
}

namespace {

NdArray<float> layout_from(const TactileTransformConfig& config, const NdArray<float>& given) {
  NdArray<float> layout({kMags, 2});
  if (!config.sa_layout_mm.empty()) {
    for (size_t i = 0; i < layout.data.size(); ++i) {
      layout.data[i] = static_cast<float>(config.sa_layout_mm[i]);
    }
  } else if (!given.empty()) {
    if (given.shape != std::vector<int64_t>{kMags, 2}) {
      throw Error("tactile layout: expected shape [5, 2] (x, y in mm), found " +
                  shape_string(given.shape));
    }
    layout = given;
  } else {
    const auto& def = default_tactile_layout_mm();
    for (int m = 0; m < kMags; ++m) {
      layout.data[static_cast<size_t>(2 * m)] = def[static_cast<size_t>(m)][0];
      layout.data[static_cast<size_t>(2 * m + 1)] = def[static_cast<size_t>(m)][1];
    }
  }
  return layout;
}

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

/// Everything both paths compute the same way: one scalogram frame from 10 windows, the
/// band-pass filters, and the SA image from magnetometer values. Sharing this object is what
/// makes the offline and online outputs identical.
class TransformCore {
 public:
  TransformCore(const TactileTransformConfig& config, const NdArray<float>& layout)
      : config_(config),
        ks_(config.frame_samples()),
        lw_(config.cwt_window_samples()),
        f_(config.image_height),
        w_(config.image_width),
        imager_(layout.data, sa_grid(config)) {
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

  int64_t frame_floats() const { return int64_t{kSensors} * kTactileBands * f_ * w_; }
  float zero_value() const { return zero_value_; }
  const Sos& sos(int band) const { return sos_[static_cast<size_t>(band)]; }
  const KdeImager& imager() const { return imager_; }

  /// One frame: windows[c] points at lw_ samples of channel c (sensor-major), the last `valid`
  /// of which are real (the rest zero). out: [2 sensors][2 bands][F][W].
  void frame(const float* const* windows, int64_t valid, float* out) {
    const int64_t s = config_.num_scales;
    for (int sensor = 0; sensor < kSensors; ++sensor) {
      for (int band = 0; band < kTactileBands; ++band) {
        std::fill(agg_.begin(), agg_.end(), 0.0f);
        for (int m = 0; m < kMags; ++m) {
          const float* x = windows[sensor * kMags + m];
          // Remove the window's mean (its real samples only), so the jump from the zero
          // extension to the field's DC level does not leak into the scalogram.
          double sum = 0;
          for (int64_t i = lw_ - valid; i < lw_; ++i) sum += x[i];
          const auto mean = static_cast<float>(valid > 0 ? sum / static_cast<double>(valid) : 0.0);
          std::fill(window_.begin(), window_.end(), 0.0f);
          for (int64_t i = lw_ - valid; i < lw_; ++i) window_[static_cast<size_t>(i)] = x[i] - mean;
          cwt_[static_cast<size_t>(band)].magnitude(window_.data(), mag_.data());
          accumulate(m == 0);
        }
        finish_aggregate();
        float* dst = out + (sensor * kTactileBands + band) * f_ * w_;
        resample_rows(agg_.data(), s, dst);
        compress(dst);
      }
    }
  }

  /// SA image from v[10] (sensor-major), into out[2][H][W].
  void sa(const double* v, float* out) const {
    const int64_t hw = int64_t{config_.sa_height} * config_.sa_width;
    for (int sensor = 0; sensor < kSensors; ++sensor) {
      float values[kMags];
      for (int m = 0; m < kMags; ++m) values[m] = static_cast<float>(v[sensor * kMags + m]);
      imager_.image(values, out + sensor * hw);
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

  void finish_aggregate() {
    const Aggregation how = config_.aggregation;
    if (how == Aggregation::kMean) {
      for (float& a : agg_) a /= static_cast<float>(kMags);
    } else if (how == Aggregation::kRms) {
      for (float& a : agg_) a = std::sqrt(a / static_cast<float>(kMags));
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
  int64_t ks_, lw_, f_, w_;
  std::vector<Cwt> cwt_;
  std::vector<Sos> sos_;
  KdeImager imager_;
  std::vector<float> window_, mag_, agg_;
  float zero_value_ = 0.0f;
};

void allocate(const TactileTransformConfig& c, TactileStepOutput& out) {
  const std::vector<int64_t> scal = {c.scalogram_channels(), c.image_height, c.image_width};
  const std::vector<int64_t> band = {kSensors, kTactileBands, c.history_samples()};
  const std::vector<int64_t> sa = {kSensors, c.sa_height, c.sa_width};
  if (out.scalograms.shape != scal) out.scalograms = NdArray<float>(scal);
  if (out.bandpassed.shape != band) out.bandpassed = NdArray<float>(band);
  if (out.sa_images.shape != sa) out.sa_images = NdArray<float>(sa);
}

/// Copies the k most recent frames (frame(i) gives frame i's [2][2][F][W] block) into the
/// channel order (sensor * 2 + band) * k + slot, oldest slot first; missing frames are the
/// normalised zero image.
template <typename FrameAt>
void stack_frames(const TactileTransformConfig& c, int64_t completed, float zero_value,
                  const FrameAt& frame, float* out) {
  const int64_t k = c.num_frames;
  const int64_t fw = int64_t{c.image_height} * c.image_width;
  for (int64_t slot = 0; slot < k; ++slot) {
    const int64_t index = completed - k + slot;
    for (int sb = 0; sb < kSensors * kTactileBands; ++sb) {
      float* dst = out + (sb * k + slot) * fw;
      if (index < 0) {
        std::fill(dst, dst + fw, zero_value);
      } else {
        std::memcpy(dst, frame(index) + sb * fw, static_cast<size_t>(fw) * sizeof(float));
      }
    }
  }
}

/// The sample counts that both paths size their rings, windows and frames by.
struct FrameSizes {
  explicit FrameSizes(const TactileTransformConfig& c)
      : ks(c.frame_samples()),
        hop(c.frame_hop_samples()),
        lw(c.cwt_window_samples()),
        hist(c.history_samples()),
        base_n(c.baseline_samples()),
        sa_n(c.sa_window_samples()) {}
  int64_t ks;      ///< one frame
  int64_t hop;     ///< between frame ends
  int64_t lw;      ///< the CWT window
  int64_t hist;    ///< the band-passed history
  int64_t base_n;  ///< the baseline window
  int64_t sa_n;    ///< the SA window
};

}  // namespace

NdArray<float> tactile_layout_for(const Episode& episode, const TactileTransformConfig& config) {
  return layout_from(config, episode.tactile_layout_mm);
}

// ---------------------------------------------------------------------------------------------
// Online path.

struct TactileStream::Impl : FrameSizes {
  TactileTransformConfig config;
  TransformCore core;
  int64_t cap;  // raw ring capacity; each channel stores 2 * cap (mirrored) for contiguity
  std::vector<float> raw;  // [10][2 * cap]
  int64_t seen = 0;
  std::array<double, kChannels> baseline_sum{};
  std::vector<SosFilter> filters;  // [sensor * 2 + band]
  std::vector<float> series;       // [4][2 * hist] mirrored ring
  std::vector<float> frames;       // [k][frame_floats] ring
  int64_t completed = 0;

  Impl(const TactileTransformConfig& c, const NdArray<float>& layout)
      : FrameSizes(c), config(c), core(c, layout_from(c, layout)) {
    cap = std::max(lw, sa_n) + 1;
    for (int sensor = 0; sensor < kSensors; ++sensor) {
      for (int band = 0; band < kTactileBands; ++band) filters.emplace_back(core.sos(band));
    }
    reset();
  }

  void reset() {
    raw.assign(static_cast<size_t>(kChannels * 2 * cap), 0.0f);
    series.assign(static_cast<size_t>(kSensors * kTactileBands * 2 * hist), 0.0f);
    frames.assign(static_cast<size_t>(config.num_frames * core.frame_floats()), 0.0f);
    seen = 0;
    completed = 0;
    baseline_sum.fill(0.0);
    for (auto& f : filters) f.reset();
  }

  const float* recent(int c, int64_t count) const {
    const int64_t pos = seen % cap;
    return raw.data() + c * 2 * cap + pos + cap - count;
  }

  void push_one(const float* sample) {
    const int64_t pos = seen % cap;
    for (int c = 0; c < kChannels; ++c) {
      float* ring = raw.data() + c * 2 * cap;
      ring[pos] = sample[c];
      ring[pos + cap] = sample[c];
      if (seen < base_n) baseline_sum[static_cast<size_t>(c)] += sample[c];
    }
    const int64_t spos = seen % hist;
    for (int sensor = 0; sensor < kSensors; ++sensor) {
      double mean = 0;
      for (int m = 0; m < kMags; ++m) mean += sample[sensor * kMags + m];
      mean /= kMags;
      for (int band = 0; band < kTactileBands; ++band) {
        const int fb = sensor * kTactileBands + band;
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
      const float* windows[kChannels];
      for (int c = 0; c < kChannels; ++c) windows[c] = recent(c, lw);
      float* slot = frames.data() + (completed % config.num_frames) * core.frame_floats();
      core.frame(windows, std::min(seen, lw), slot);
      ++completed;
    }
  }
};

TactileStream::TactileStream(const TactileTransformConfig& config, double tactile_rate_hz,
                             const NdArray<float>& layout_mm)
    : impl_(std::make_unique<Impl>(config.resolved(tactile_rate_hz, "tactile stream"), layout_mm)) {
}

TactileStream::~TactileStream() = default;
TactileStream::TactileStream(TactileStream&&) noexcept = default;
TactileStream& TactileStream::operator=(TactileStream&&) noexcept = default;

void TactileStream::push(const float* samples, int64_t n) {
  for (int64_t i = 0; i < n; ++i) impl_->push_one(samples + i * kChannels);
}

void TactileStream::push(const NdArray<float>& samples) {
  if (samples.empty() && samples.data.empty()) return;
  if (samples.rank() != 3 || samples.dim(1) != kSensors || samples.dim(2) != kMags) {
    throw Error("tactile stream: samples: expected shape [n, 2, 5], found " +
                shape_string(samples.shape));
  }
  push(samples.data.data(), samples.dim(0));
}

void TactileStream::outputs(TactileStepOutput& out) const {
  const Impl& d = *impl_;
  allocate(d.config, out);
  stack_frames(
      d.config, d.completed, d.core.zero_value(),
      [&](int64_t i) {
        return d.frames.data() + (i % d.config.num_frames) * d.core.frame_floats();
      },
      out.scalograms.data.data());
  // Band-passed series: the last hist samples, zeros before the first.
  const int64_t have = std::min(d.seen, d.hist);
  const int64_t pos = d.seen % d.hist;
  for (int fb = 0; fb < kSensors * kTactileBands; ++fb) {
    float* dst = out.bandpassed.data.data() + fb * d.hist;
    std::fill(dst, dst + (d.hist - have), 0.0f);
    const float* ring = d.series.data() + fb * 2 * d.hist + pos + d.hist - have;
    std::memcpy(dst + (d.hist - have), ring, static_cast<size_t>(have) * sizeof(float));
  }
  // SA: recent mean minus baseline.
  double v[kChannels] = {};
  if (d.seen > 0) {
    const int64_t n = std::min(d.seen, d.sa_n);
    const int64_t nb = std::min(d.seen, d.base_n);
    for (int c = 0; c < kChannels; ++c) {
      const float* x = d.recent(c, n);
      double sum = 0;
      for (int64_t i = 0; i < n; ++i) sum += x[i];
      const double baseline = d.config.baseline_ut.empty()
                                  ? d.baseline_sum[static_cast<size_t>(c)] / static_cast<double>(nb)
                                  : d.config.baseline_ut[static_cast<size_t>(c)];
      v[c] = sum / static_cast<double>(n) - baseline;
    }
  }
  d.core.sa(v, out.sa_images.data.data());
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

// ---------------------------------------------------------------------------------------------
// Offline path.

struct TactileEpisodeTransform::Impl : FrameSizes {
  TactileTransformConfig config;
  TransformCore core;
  std::vector<int64_t> ends;
  int64_t n = 0;
  std::vector<float> x;          // [N][10]
  std::vector<float> frames;     // [num_frames_total][frame_floats]
  std::vector<float> series;     // [4][N]
  std::vector<double> baseline;  // [10][min(N, base_n) + 1] running sums of the leading window

  Impl(const Episode& ep, const TactileTransformConfig& c)
      : FrameSizes(c),
        config(c),
        core(c, layout_from(c, ep.tactile_layout_mm)),
        ends(tactile_step_ends(ep)),
        n(ep.num_tactile_samples()) {
    x = ep.tactile.data;
    // Band-passed series, exactly as the stream runs its filters.
    series.assign(static_cast<size_t>(kSensors * kTactileBands * n), 0.0f);
    for (int sensor = 0; sensor < kSensors; ++sensor) {
      for (int band = 0; band < kTactileBands; ++band) {
        SosFilter filter(core.sos(band));
        float* dst = series.data() + (sensor * kTactileBands + band) * n;
        for (int64_t i = 0; i < n; ++i) {
          double mean = 0;
          for (int m = 0; m < kMags; ++m)
            mean += x[static_cast<size_t>(i * kChannels + sensor * kMags + m)];
          mean /= kMags;
          if (i == 0) filter.reset_steady(mean);
          dst[i] = static_cast<float>(filter.process_one(mean));
        }
      }
    }
    // Baseline running sums over the leading window.
    baseline.assign(static_cast<size_t>(kChannels * (std::min(n, base_n) + 1)), 0.0);
    for (int c = 0; c < kChannels; ++c) {
      double sum = 0;
      for (int64_t i = 0; i < std::min(n, base_n); ++i) {
        sum += x[static_cast<size_t>(i * kChannels + c)];
        baseline[static_cast<size_t>(c * (std::min(n, base_n) + 1) + i + 1)] = sum;
      }
    }
    // Frames: end e_i = ks + i * hop <= n.
    const int64_t total = n >= ks ? (n - ks) / hop + 1 : 0;
    frames.assign(static_cast<size_t>(total * core.frame_floats()), 0.0f);
    std::vector<float> windows_data(static_cast<size_t>(kChannels * lw));
    const float* windows[kChannels];
    for (int64_t i = 0; i < total; ++i) {
      const int64_t end = ks + i * hop;
      const int64_t valid = std::min(end, lw);
      for (int c = 0; c < kChannels; ++c) {
        float* w = windows_data.data() + c * lw;
        std::fill(w, w + (lw - valid), 0.0f);
        for (int64_t j = 0; j < valid; ++j) {
          w[lw - valid + j] = x[static_cast<size_t>((end - valid + j) * kChannels + c)];
        }
        windows[c] = w;
      }
      core.frame(windows, valid, frames.data() + i * core.frame_floats());
    }
  }

  double baseline_at(int c, int64_t seen) const {
    const int64_t nb = std::min(seen, base_n);
    return baseline[static_cast<size_t>(c * (std::min(n, base_n) + 1) + nb)] /
           static_cast<double>(nb);
  }
};

TactileEpisodeTransform::TactileEpisodeTransform(const Episode& episode,
                                                 const TactileTransformConfig& config) {
  if (!episode.has_tactile()) {
    throw Error("tactile transform: episode: expected tactile data [N, 2, 5], found none");
  }
  if (episode.tactile.rank() != 3 || episode.tactile.dim(1) != kSensors ||
      episode.tactile.dim(2) != kMags) {
    throw Error("tactile transform: /observations/tactile: expected shape [N, 2, 5], found " +
                shape_string(episode.tactile.shape));
  }
  impl_ = std::make_unique<Impl>(episode, config.resolved(episode.tactile_rate_hz, "episode"));
}

TactileEpisodeTransform::~TactileEpisodeTransform() = default;
TactileEpisodeTransform::TactileEpisodeTransform(TactileEpisodeTransform&&) noexcept = default;

int64_t TactileEpisodeTransform::num_steps() const {
  return static_cast<int64_t>(impl_->ends.size());
}

const TactileTransformConfig& TactileEpisodeTransform::config() const {
  return impl_->config;
}

void TactileEpisodeTransform::step(int64_t t, TactileStepOutput& out) const {
  const Impl& d = *impl_;
  if (t < 0 || t >= num_steps()) {
    throw Error("tactile transform: step: expected 0.." + std::to_string(num_steps() - 1) +
                ", found " + std::to_string(t));
  }
  allocate(d.config, out);
  const int64_t seen = d.ends[static_cast<size_t>(t)];
  const int64_t completed = seen >= d.ks ? (seen - d.ks) / d.hop + 1 : 0;
  stack_frames(
      d.config, completed, d.core.zero_value(),
      [&](int64_t i) { return d.frames.data() + i * d.core.frame_floats(); },
      out.scalograms.data.data());
  const int64_t have = std::min(seen, d.hist);
  for (int fb = 0; fb < kSensors * kTactileBands; ++fb) {
    float* dst = out.bandpassed.data.data() + fb * d.hist;
    std::fill(dst, dst + (d.hist - have), 0.0f);
    std::memcpy(dst + (d.hist - have), d.series.data() + fb * d.n + seen - have,
                static_cast<size_t>(have) * sizeof(float));
  }
  double v[kChannels] = {};
  if (seen > 0) {
    const int64_t count = std::min(seen, d.sa_n);
    for (int c = 0; c < kChannels; ++c) {
      double sum = 0;
      for (int64_t i = seen - count; i < seen; ++i)
        sum += d.x[static_cast<size_t>(i * kChannels + c)];
      const double baseline = d.config.baseline_ut.empty()
                                  ? d.baseline_at(c, seen)
                                  : d.config.baseline_ut[static_cast<size_t>(c)];
      v[c] = sum / static_cast<double>(count) - baseline;
    }
  }
  d.core.sa(v, out.sa_images.data.data());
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
  NdArray<float> out({kSensors, kTactileBands, d.config.image_height, d.config.image_width});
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
