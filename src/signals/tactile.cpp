#include "signals/tactile.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "signals/checks.h"
#include "signals/cwt.h"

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

}  // namespace craft::signals
