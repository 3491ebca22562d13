#pragma once
// The mechanoreceptor transform of the paper's Sec. 2.3, per control step: RA1/RA2 scalogram
// frames (estimator input), band-passed RA1/RA2 series (seq-MLP input) and SA pressure images
// (policy input), for any skin (domain/episode.h TactileGeometry). docs/signals.md is the
// contract.
//
// Two paths, one result (the train/serve contract, tested to 1e-6):
//   - TactileStream: online. Each control step, push() the step's new samples [n, S, M(, 3)] and
//     read the step's outputs. Ring buffers keep the history; a scalogram frame is computed
//     once, when its last sample arrives, and reused by the next k-1 steps' stacks.
//   - TactileEpisodeTransform: offline. Computes an episode's frames, series and images once,
//     then gives any step's outputs (aligned with domain/episode.h tactile_step_ends).
//
// Samples are taken as uniform at tactile_rate_hz (the sensor's nominal rate; timestamps
// only align samples to control steps).

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/ndarray.h"
#include "domain/episode.h"

namespace craft::signals {

// The field-table to_json (core/config.h), found by argument-dependent lookup for this
// namespace's structs.
using craft::to_json;

inline constexpr int kTactileBands = 2;  ///< RA1, RA2

/// How the |W| of a channel group's series (its taxels, and axes) combine.
enum class Aggregation { kMean, kMax, kRms };
constexpr std::array<EnumName<Aggregation>, 3> enum_names(Aggregation) {
  return {{{Aggregation::kMean, "mean"}, {Aggregation::kMax, "max"}, {Aggregation::kRms, "rms"}}};
}

/// What the RA scalograms and band-passed series are made of: each taxel's field magnitude
/// (the paper), or each axis of its field vector (3-axis skins; shear often shows slip first).
enum class RaSource { kMagnitude, kAxes };
constexpr std::array<EnumName<RaSource>, 2> enum_names(RaSource) {
  return {{{RaSource::kMagnitude, "magnitude"}, {RaSource::kAxes, "axes"}}};
}

/// With ra_source "axes": a channel group per axis, or the three axes aggregated together.
enum class AxisPooling { kPerAxis, kAcrossAxes };
constexpr std::array<EnumName<AxisPooling>, 2> enum_names(AxisPooling) {
  return {{{AxisPooling::kPerAxis, "per_axis"}, {AxisPooling::kAcrossAxes, "across_axes"}}};
}

/// What the SA images show: the field magnitude (the paper) or the axis normal to the pad (z).
enum class SaSource { kMagnitude, kNormal };
constexpr std::array<EnumName<SaSource>, 2> enum_names(SaSource) {
  return {{{SaSource::kMagnitude, "magnitude"}, {SaSource::kNormal, "normal"}}};
}

/// Features per sensor, or one set over every sensor's taxels.
enum class SensorPooling { kPerSensor, kPooled };
constexpr std::array<EnumName<SensorPooling>, 2> enum_names(SensorPooling) {
  return {{{SensorPooling::kPerSensor, "per_sensor"}, {SensorPooling::kPooled, "pooled"}}};
}

/// How the compressed scalogram is normalised (TactileTransformConfig::normalization).
enum class ScalogramNormalization { kFixed, kPerFrame };
constexpr std::array<EnumName<ScalogramNormalization>, 2> enum_names(ScalogramNormalization) {
  return {{{ScalogramNormalization::kFixed, "fixed"},
           {ScalogramNormalization::kPerFrame, "per_frame"}}};
}

/// Every setting of the transform. Lengths are in seconds and become samples at the tactile
/// rate (rounded as documented per field), so one config serves 1 kHz simulation and
/// 400-600 Hz real sensors alike.
struct TactileTransformConfig {
  /// Sensor rate. 0: take it from the episode (offline) or the caller (stream); a positive
  /// value must then match.
  double tactile_rate_hz = 0.0;

  // RA bands (paper Sec. 2.3): both the CWT frequency range and the band-pass edges.
  double ra1_low_hz = 5.0;
  double ra1_high_hz = 150.0;
  double ra2_low_hz = 20.0;
  double ra2_high_hz = 200.0;

  // Scalograms.
  int num_scales = 64;  ///< CWT scales per band, log-spaced, ascending
  double omega0 = 6.0;  ///< Morlet centre frequency
  /// Frame length k_s = h * image_width, h the integer with no prime factor above 5 nearest to
  /// frame_length_s * rate / image_width (256 samples at 1 kHz with the defaults, 192 at 833 Hz
  /// with width 16): any rate works, and the CWT's column hop h stays FFT-friendly.
  double frame_length_s = 0.256;
  /// Frame hop: 0 = k_s (frames do not overlap), else round(frame_hop_s * rate) samples.
  double frame_hop_s = 0.0;
  int num_frames = 4;  ///< k frames stacked along channels
  /// CWT window per frame: the samples ending at the frame's end (zero before the stream's
  /// first sample and after the frame's end). Rounded to samples; must be >= k_s and >= the
  /// wavelet's need at each band's low edge (2 * s(f_low)).
  double cwt_window_s = 1.024;
  int image_height = 64;  ///< F: frequency rows (resampled linearly from num_scales)
  int image_width = 64;   ///< W: columns per frame; column j is |W| at the centre of its span
  /// How a channel group's |W| combine: "mean" | "max" | "rms".
  Aggregation aggregation = Aggregation::kMean;
  /// The channel groups (docs/signals.md, "Channel groups"): per sensor (or pooled), each of
  /// its taxels' magnitudes, or of their axes (per axis or across axes).
  RaSource ra_source = RaSource::kMagnitude;
  AxisPooling ra_axes = AxisPooling::kPerAxis;
  SaSource sa_source = SaSource::kMagnitude;
  SensorPooling sensors = SensorPooling::kPerSensor;
  /// Compression: c = log1p(|W|_agg / scalogram_log_ref), then normalisation:
  /// "fixed": (c - scalogram_mean) / scalogram_std; "per_frame": z-score over each F x W
  /// image (std floored at 1e-6). Missing frames (stream start) are the normalised zero image.
  double scalogram_log_ref = 1.0;
  ScalogramNormalization normalization = ScalogramNormalization::kFixed;
  double scalogram_mean = 0.0;
  double scalogram_std = 1.0;

  // Band-passed series (seq-MLP): causal Butterworth of the mean of a channel group's series,
  // started in the steady state of the first sample, over the last num_frames * k_s samples.
  int bandpass_order = 4;  ///< per band edge; the cascade has this many sections
  /// Points of the series a step gives: 0 = its num_frames * k_s samples, which depend on the
  /// rate; > 0 = those samples resampled linearly to this many, so that episodes at different
  /// rates (a tool sampling by angle) give one input shape.
  int series_length = 0;

  // SA images.
  int sa_height = 32;
  int sa_width = 32;
  std::vector<double> sa_extent_mm = {-10.0, 10.0, -10.0, 10.0};  ///< xmin, xmax, ymin, ymax
  double sa_sigma_mm = 3.0;
  /// 2 * M numbers (x, y per taxel) used for every sensor; empty: the skin's own layout.
  std::vector<double> sa_layout_mm;
  /// v_m = (mean of the last sa_window_s of samples, >= 1 sample) - baseline_m.
  double sa_window_s = 0.02;
  /// No-contact baseline: the mean of each taxel's SA value over the first baseline_window_s of
  /// the stream (until that many samples exist: the mean of those seen so far), unless
  /// baseline_ut gives S * M calibration values (sensor-major [S, M], uT).
  double baseline_window_s = 0.1;
  std::vector<double> baseline_ut;

  template <class V>
  void fields(V& v) {
    v("tactile_rate_hz", tactile_rate_hz);
    v("ra1_low_hz", ra1_low_hz);
    v("ra1_high_hz", ra1_high_hz);
    v("ra2_low_hz", ra2_low_hz);
    v("ra2_high_hz", ra2_high_hz);
    v("num_scales", num_scales);
    v("omega0", omega0);
    v("frame_length_s", frame_length_s);
    v("frame_hop_s", frame_hop_s);
    v("num_frames", num_frames);
    v("cwt_window_s", cwt_window_s);
    v("image_height", image_height);
    v("image_width", image_width);
    v("aggregation", aggregation);
    v("ra_source", ra_source);
    v("ra_axes", ra_axes);
    v("sa_source", sa_source);
    v("sensors", sensors);
    v("scalogram_log_ref", scalogram_log_ref);
    v("normalization", normalization);
    v("scalogram_mean", scalogram_mean);
    v("scalogram_std", scalogram_std);
    v("bandpass_order", bandpass_order);
    v("series_length", series_length);
    v("sa_height", sa_height);
    v("sa_width", sa_width);
    v("sa_extent_mm", sa_extent_mm);
    v("sa_sigma_mm", sa_sigma_mm);
    v("sa_layout_mm", sa_layout_mm);
    v("sa_window_s", sa_window_s);
    v("baseline_window_s", baseline_window_s);
    v("baseline_ut", baseline_ut);
  }

  /// Throws Error "<source>: tactile.<field>: expected ..., found ..." for any bad value,
  /// including band edges at or above Nyquist once the rate is known.
  void validate(const std::string& source = "") const;

  /// A copy with tactile_rate_hz = source_rate_hz (when 0), validated; Error when a positive
  /// configured rate differs from the source's.
  TactileTransformConfig resolved(double source_rate_hz, const std::string& source = "") const;

  // Derived sizes (valid on a resolved config).
  int64_t frame_samples() const;      ///< k_s
  int64_t frame_hop_samples() const;  ///< hop between frame ends
  int64_t cwt_window_samples() const;
  int64_t history_samples() const;  ///< num_frames * k_s: the band-passed samples kept
  int64_t series_points() const;    ///< L: series_length, or history_samples() when 0
  int64_t baseline_samples() const;
  int64_t sa_window_samples() const;

  /// Throws Error "<source>: tactile.<field>: expected ..., found ..." when a setting does not
  /// fit the skin: an axis source for a 1-axis skin, a layout or baseline of another length.
  void validate_for(const TactileGeometry& geometry, const std::string& source = "") const;
  /// G: the RA channel groups for the skin (S or 1 per axis set: docs/signals.md).
  int64_t ra_groups(const TactileGeometry& geometry) const;
  /// Channels of TactileStepOutput::scalograms: G * 2 bands * num_frames.
  int64_t scalogram_channels(const TactileGeometry& geometry) const;
  /// SA images per step: S per sensor, 1 pooled.
  int64_t sa_images(const TactileGeometry& geometry) const;
  /// [G] what each RA channel group holds: "sensor_0", "sensor_0 x", "all sensors z", ...
  std::vector<std::string> ra_group_names(const TactileGeometry& geometry) const;
  /// [I] what each SA image shows: the sensor's name, or "all sensors".
  std::vector<std::string> sa_image_names(const TactileGeometry& geometry) const;
};

/// RA band edges for a tactile rate, as docs/signals.md recommends them ("Bands for low
/// rates"): RA2 ends at 90 % of Nyquist and starts at 40 % of its end; RA1 ends at half RA2's
/// end and starts at config.ra1_low_hz, or higher where the CWT window cannot resolve it
/// (omega0 / (pi * cwt_window_s)). Whole hertz.
struct RaBands {
  double ra1_low_hz = 0.0;
  double ra1_high_hz = 0.0;
  double ra2_low_hz = 0.0;
  double ra2_high_hz = 0.0;
  /// "<prefix>ra1_low_hz=5 <prefix>ra1_high_hz=12 ..." as --set takes them.
  std::string settings(const std::string& prefix) const;
};
RaBands bands_for_rate(double rate_hz, const TactileTransformConfig& config);

/// One control step's outputs, for G RA channel groups (group 0 = sensor 0's, or its x axis's,
/// docs/signals.md) and I SA images.
///   scalograms [G * 2 * k, F, W]: channel = (group * 2 + band) * k + frame, band 0 = RA1,
///              frame 0 = oldest of the k most recent completed frames, row 0 = low frequency.
///   bandpassed [G, 2, L]: group, band (RA1, RA2), the last L samples oldest first (zeros
///              before the stream's first sample).
///   sa_images  [I, H, W]: per sensor (or one pooled), row 0 = ymin.
struct TactileStepOutput {
  NdArray<float> scalograms;
  NdArray<float> bandpassed;
  NdArray<float> sa_images;
};

/// The online path. Not thread-safe; one per robot.
class TactileStream {
 public:
  /// `config` is resolved against `tactile_rate_hz` (> 0) and validated for `geometry`, whose
  /// layout is used unless the config's sa_layout_mm replaces it.
  TactileStream(const TactileTransformConfig& config, double tactile_rate_hz,
                const TactileGeometry& geometry = paper_tactile_geometry());
  ~TactileStream();
  TactileStream(TactileStream&&) noexcept;
  TactileStream& operator=(TactileStream&&) noexcept;

  /// Appends n >= 0 new samples, [n, S, M] or [n, S, M, 3] row-major as the geometry says.
  /// Completes and caches any scalogram frame whose last sample arrives.
  void push(const float* samples, int64_t n);
  /// samples: [n] + geometry().sample_shape() (Error naming both shapes otherwise).
  void push(const NdArray<float>& samples);
  /// The outputs after everything pushed so far (allocates `out` on first use only).
  void outputs(TactileStepOutput& out) const;
  /// push() then outputs(): one control step.
  TactileStepOutput step(const NdArray<float>& new_samples);

  /// Forgets all history (a new episode).
  void reset();
  int64_t samples_seen() const;
  /// Scalogram frames completed so far.
  int64_t frames_completed() const;
  const TactileTransformConfig& config() const;
  const TactileGeometry& geometry() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The offline path for one episode (training). Thread-safe to read after construction.
class TactileEpisodeTransform {
 public:
  /// Error "<source>: ..." when the episode has no tactile data, its rate conflicts with the
  /// config or the config does not fit its skin; `source` names it (its file, when known).
  TactileEpisodeTransform(const Episode& episode, const TactileTransformConfig& config,
                          const std::string& source = "episode");
  ~TactileEpisodeTransform();
  TactileEpisodeTransform(TactileEpisodeTransform&&) noexcept;

  int64_t num_steps() const;
  const TactileTransformConfig& config() const;
  /// Outputs of control step t (0 <= t < num_steps()): identical to a TactileStream fed the
  /// episode step by step with tactile_step_ends(episode).
  void step(int64_t t, TactileStepOutput& out) const;
  TactileStepOutput step(int64_t t) const;

  const TactileGeometry& geometry() const;

  /// Every scalogram frame of the episode, in order: frame i ends at sample
  /// k_s + i * hop (exclusive) and is [G groups, 2 bands, F, W] (normalised, as stacked).
  int64_t num_frames() const;
  int64_t frame_end_sample(int64_t i) const;
  NdArray<float> frame(int64_t i) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The taxel positions the SA images use for a skin: [S, M, 2] (x, y) in mm, the config's
/// sa_layout_mm for every sensor, else the geometry's own.
NdArray<float> sa_layout_mm(const TactileGeometry& geometry, const TactileTransformConfig& config);

}  // namespace craft::signals
