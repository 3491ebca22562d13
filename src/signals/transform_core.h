#pragma once
// Internal to src/signals: the parts that the streaming and the episode transform share (the
// channel plan, the frame core, the output layout and the sample counts).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "signals/butterworth.h"
#include "signals/cwt.h"
#include "signals/kde.h"
#include "signals/tactile.h"

namespace craft::signals::detail {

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

  ChannelPlan(const TactileTransformConfig& c, const TactileGeometry& g);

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
  TransformCore(const TactileTransformConfig& config, const TactileGeometry& geometry);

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
  void frame(const float* const* windows, int64_t valid, float* out);

  /// SA images from the taxels' values v[S * M] (recent mean minus baseline), into out[I][H][W].
  /// `scratch` holds one image's values; the online path keeps it, so a step allocates nothing
  /// (the offline path reads from several threads, so the core itself holds no scratch).
  void sa(const double* v, float* out, std::vector<float>& scratch) const;

 private:
  void accumulate(bool first);
  void finish_aggregate(float members);
  /// [S, W] -> [F, W], linear along frequency with the end rows aligned.
  void resample_rows(const float* src, int64_t s, float* dst) const;
  void compress(float* img) const;

  TactileTransformConfig config_;
  ChannelPlan plan_;
  int64_t ks_, lw_, f_, w_;
  std::vector<Cwt> cwt_;
  std::vector<Sos> sos_;
  std::vector<KdeImager> imagers_;  ///< [I]
  std::vector<float> window_, mag_, agg_;
  float zero_value_ = 0.0f;
};

/// Sizes `out` for this config and skin (kept when it already fits, so a step allocates nothing).
void allocate(const TransformCore& core, const TactileTransformConfig& c, TactileStepOutput& out);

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
                  std::vector<float>& scratch, float* dst);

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
                                    const TactileGeometry& geometry, const std::string& source);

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

}  // namespace craft::signals::detail
