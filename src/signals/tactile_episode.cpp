// The episode tactile transform (TactileEpisodeTransform): every frame and filtered series of
// a recorded episode computed once, each step read from them.

#include <algorithm>
#include <cstring>

#include "core/error.h"
#include "signals/tactile.h"
#include "signals/transform_core.h"

namespace craft::signals {

struct TactileEpisodeTransform::Impl : detail::FrameSizes {
  TactileTransformConfig config;
  TactileGeometry geometry;
  detail::TransformCore core;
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
      : detail::FrameSizes(c),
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
      episode, detail::resolved_for(config, episode.tactile_rate_hz, geometry, source), geometry);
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
  detail::allocate(d.core, d.config, out);
  const int64_t seen = d.ends[static_cast<size_t>(t)];
  const int64_t completed = seen >= d.ks ? (seen - d.ks) / d.hop + 1 : 0;
  detail::stack_frames(
      d.config, d.core.groups(), completed, d.core.zero_value(),
      [&](int64_t i) { return d.frames.data() + i * d.core.frame_floats(); },
      out.scalograms.data.data());
  const int64_t have = std::min(seen, d.hist);
  for (int64_t fb = 0; fb < d.core.groups() * kTactileBands; ++fb) {
    detail::write_series(d.series.data() + fb * d.n + seen - have, have, d.hist, d.points,
                         d.series_scratch, out.bandpassed.data.data() + fb * d.points);
  }
  const int64_t count = std::min(seen, d.sa_n);
  std::vector<double> v;
  detail::sa_values(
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
