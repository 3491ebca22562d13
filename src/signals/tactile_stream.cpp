// The streaming tactile transform (TactileStream): rings of the recent samples, the band-pass
// filters run sample by sample, and the frames completed so far.

#include <algorithm>
#include <cstring>

#include "core/error.h"
#include "signals/tactile.h"
#include "signals/transform_core.h"

namespace craft::signals {

struct TactileStream::Impl : detail::FrameSizes {
  TactileTransformConfig config;
  TactileGeometry geometry;
  detail::TransformCore core;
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
      : detail::FrameSizes(c),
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
          detail::resolved_for(config, tactile_rate_hz, geometry, "tactile stream"), geometry)) {}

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

void TactileStream::outputs(TactileStepOutput& out) const {
  const Impl& d = *impl_;
  detail::allocate(d.core, d.config, out);
  detail::stack_frames(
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
    detail::write_series(ring, have, d.hist, d.points, d.series_scratch,
                         out.bandpassed.data.data() + fb * d.points);
  }
  // SA: recent mean minus baseline.
  const int64_t n = std::min(d.seen, d.sa_n);
  const int64_t nb = std::min(d.seen, d.base_n);
  detail::sa_values(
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
}  // namespace craft::signals
