// Benchmarks of src/signals (Google Benchmark), registered with BENCHMARK().
// bench/reference_signals.py times the PyWavelets/scipy equivalents in the same run and prints
// the ratios (docs/benchmarks.md, "Signals").

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <vector>

#include "signals/butterworth.h"
#include "signals/cwt.h"
#include "signals/kde.h"
#include "signals/tactile.h"

namespace craft::signals {
namespace {

std::vector<float> noise_signal(int64_t n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> noise;
  std::vector<float> x(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) {
    x[static_cast<size_t>(i)] = std::sin(0.25f * static_cast<float>(i)) + 0.3f * noise(rng);
  }
  return x;
}

/// One N-sample signal, S log-spaced scales over 5-150 Hz at fs 1000, |W| [S, N] out, by a
/// transform of type T (the library's Cwt, or the CwtPlainFft baseline).
template <class T>
void cwt_benchmark(benchmark::State& state) {
  const int64_t n = state.range(0);
  const int s = static_cast<int>(state.range(1));
  T cwt({1000.0, 5.0, 150.0, s, 6.0}, n);
  const auto x = noise_signal(n, 1);
  std::vector<float> out(static_cast<size_t>(n * s));
  for (auto _ : state) {
    cwt.magnitude(x.data(), out.data());
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * n * s);
}

void BM_Cwt(benchmark::State& state) {
  cwt_benchmark<Cwt>(state);
}
BENCHMARK(BM_Cwt)->Args({1024, 64})->Args({512, 32})->Args({4096, 128});

/// The textbook FFT method: full-length multiply and inverse per scale (the baseline).
void BM_CwtPlainFft(benchmark::State& state) {
  cwt_benchmark<CwtPlainFft>(state);
}
BENCHMARK(BM_CwtPlainFft)->Args({1024, 64})->Args({512, 32})->Args({4096, 128});

/// The tactile frame's CWT: 1024-sample window, 64 scales, only the last frame's 64 columns.
void BM_CwtFrameColumns(benchmark::State& state) {
  Cwt cwt({1000.0, 5.0, 150.0, 64, 6.0}, 1024, {768 + 1.5, 4, 64});
  const auto x = noise_signal(1024, 2);
  std::vector<float> out(64 * 64);
  for (auto _ : state) {
    cwt.magnitude(x.data(), out.data());
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(BM_CwtFrameColumns);

/// The RA1 band-pass (4 sections) of N samples by `filter`: sosfiltfilt or sosfilt.
template <class Filter>
void bandpass_benchmark(benchmark::State& state, Filter filter) {
  const Sos sos = butter_bandpass(4, 5.0, 150.0, 1000.0);
  const auto xf = noise_signal(state.range(0), 3);
  const std::vector<double> x(xf.begin(), xf.end());
  for (auto _ : state) benchmark::DoNotOptimize(filter(sos, x));
}

/// Zero-phase (sosfiltfilt).
void BM_Bandpass(benchmark::State& state) {
  bandpass_benchmark(
      state, [](const Sos& sos, const std::vector<double>& x) { return sosfiltfilt(sos, x); });
}
BENCHMARK(BM_Bandpass)->Arg(1024);

/// Causal (sosfilt from zero state).
void BM_BandpassCausal(benchmark::State& state) {
  bandpass_benchmark(state,
                     [](const Sos& sos, const std::vector<double>& x) { return sosfilt(sos, x); });
}
BENCHMARK(BM_BandpassCausal)->Arg(1024);

/// One SA image: 5 magnetometers onto an N x N grid.
void BM_Kde(benchmark::State& state) {
  const int64_t g = state.range(0);
  const std::vector<float> positions = {0, 0, 4, 0, -4, 0, 0, 4, 0, -4};
  KdeImager imager(positions, {g, g, -10, 10, -10, 10, 3.0});
  const float values[5] = {1.0f, 0.5f, 0.25f, 2.0f, -0.3f};
  std::vector<float> out(static_cast<size_t>(g * g));
  for (auto _ : state) {
    imager.image(values, out.data());
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(BM_Kde)->Arg(32)->Arg(64);

std::vector<float> tactile_samples(int64_t n) {
  std::mt19937_64 rng(4);
  std::normal_distribution<float> noise;
  std::vector<float> x(static_cast<size_t>(n * 10));
  for (int64_t i = 0; i < n; ++i) {
    for (int c = 0; c < 10; ++c) {
      x[static_cast<size_t>(i * 10 + c)] = 40.0f + static_cast<float>(c) +
                                           std::sin(0.377f * static_cast<float>(i + c)) +
                                           0.05f * noise(rng);
    }
  }
  return x;
}

/// The streaming path at 1 kHz: `per_step` new samples [per_step, 2, 5] per iteration in, the
/// RA1/RA2 4-frame stacks, band-passed series and SA images of both sensors out.
void tactile_stream_benchmark(benchmark::State& state, int64_t per_step) {
  const int64_t total = 1 << 16;
  const auto x = tactile_samples(total);
  TactileStream stream(TactileTransformConfig{}, 1000.0);
  TactileStepOutput out;
  int64_t pos = 0;
  for (auto _ : state) {
    if (pos + per_step > total) pos = 0;
    stream.push(x.data() + pos * 10, per_step);
    stream.outputs(out);
    benchmark::DoNotOptimize(out.scalograms.data.data());
    pos += per_step;
  }
}

/// One control step at 50 Hz: 20 samples. A frame completes every 256 samples, i.e. on about
/// 1 step in 13; this is the mean over steps.
void BM_TactileStep(benchmark::State& state) {
  tactile_stream_benchmark(state, 20);
}
BENCHMARK(BM_TactileStep);

/// The worst-case step: one whose samples complete a frame (20 CWTs of 64 scales: 2 sensors x
/// 5 magnetometers x 2 bands). Each iteration pushes a whole frame (256 samples).
void BM_TactileStepFrame(benchmark::State& state) {
  tactile_stream_benchmark(state, 256);
}
BENCHMARK(BM_TactileStepFrame);

/// The skins of docs/benchmarks.md, "Tactile step per skin": the paper's, a single vibration
/// channel, an AnySkin-class pad and a Xela-class grid pair, the last two with per-axis features.
struct BenchSkin {
  const char* name;
  double rate_hz;
  int64_t sensors, taxels, axes;
};
constexpr BenchSkin kBenchSkins[] = {{"2x5 1kHz (paper)", 1000.0, 2, 5, 1},
                                     {"1x1 2kHz", 2000.0, 1, 1, 1},
                                     {"1x5x3 400Hz per-axis", 400.0, 1, 5, 3},
                                     {"2x16x3 1kHz per-axis", 1000.0, 2, 16, 3}};

/// Steps of 1/50 s through a stream of the skin: the mean over all steps, and the p99 of the
/// steps that complete a frame (the worst a control period sees), as counters in us.
void BM_TactileStepSkin(benchmark::State& state) {
  const BenchSkin& skin = kBenchSkins[state.range(0)];
  TactileGeometry g;
  g.sensors = skin.sensors;
  g.taxels = skin.taxels;
  g.axes = skin.axes;
  for (int64_t s = 0; s < g.sensors; ++s) g.names.push_back("sensor_" + std::to_string(s));
  for (int64_t t = 0; t < g.sensors * g.taxels; ++t) {
    g.layout_mm.push_back(-7.0f + 4.7f * static_cast<float>(t % 4));
    g.layout_mm.push_back(-7.0f + 4.7f * static_cast<float>(t / 4 % 4));
  }
  TactileTransformConfig c;
  c.ra2_high_hz = std::min(c.ra2_high_hz, 0.45 * skin.rate_hz);
  if (g.axes == 3) c.ra_source = RaSource::kAxes;
  TactileStream stream(c, skin.rate_hz, g);
  const auto per_step = static_cast<int64_t>(std::llround(skin.rate_hz / 50.0));
  const int64_t width = g.values_per_sample(), total = 1 << 14;
  std::vector<float> x(static_cast<size_t>(total * width));
  for (size_t i = 0; i < x.size(); ++i) {
    x[i] = 40.0f + std::sin(0.377f * static_cast<float>(i / width) + static_cast<float>(i % 7));
  }
  TactileStepOutput out;
  std::vector<double> frame_steps_us;
  int64_t pos = 0;
  for (auto _ : state) {
    if (pos + per_step > total) pos = 0;
    const int64_t frames = stream.frames_completed();
    const auto start = std::chrono::steady_clock::now();
    stream.push(x.data() + pos * width, per_step);
    stream.outputs(out);
    const std::chrono::duration<double, std::micro> took = std::chrono::steady_clock::now() - start;
    if (stream.frames_completed() > frames) frame_steps_us.push_back(took.count());
    benchmark::DoNotOptimize(out.scalograms.data.data());
    pos += per_step;
  }
  std::sort(frame_steps_us.begin(), frame_steps_us.end());
  if (!frame_steps_us.empty()) {
    state.counters["frame_step_p99_us"] =
        frame_steps_us[static_cast<size_t>(0.99 * static_cast<double>(frame_steps_us.size() - 1))];
  }
  state.SetLabel(skin.name);
}
BENCHMARK(BM_TactileStepSkin)->DenseRange(0, 3)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace craft::signals
