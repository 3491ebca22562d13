// The per-step tactile transform: streaming == offline (the train/serve contract), frame reuse,
// each output against its definition, config JSON and every refusal.

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/error.h"
#include "signals/butterworth.h"
#include "signals/cwt.h"
#include "signals/kde.h"
#include "signals/tactile.h"
#include "test_util.h"

namespace craft::signals {
namespace {

/// An episode whose tactile signals have a DC level per magnetometer, a press, a 60 Hz and a
/// 170 Hz vibration burst and noise.
Episode vibrating_episode(int64_t steps, double rate, uint64_t seed = 5) {
  Episode ep = test::make_episode(steps, rate, false);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise;
  const int64_t n = ep.num_tactile_samples();
  for (int64_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / rate;
    for (int c = 0; c < 10; ++c) {
      double v = 40.0 + 2.0 * c + 0.05 * noise(rng);
      if (t > 0.5) v += 3.0 * (1 + c % 5) / 5.0;
      if (t > 0.7 && t < 1.2) v += 0.8 * std::sin(2 * M_PI * 60 * t + c);
      if (t > 1.0 && t < 1.5) v += 0.4 * std::sin(2 * M_PI * 170 * t * (rate / 1000.0) * 0.5 + c);
      ep.tactile.data[static_cast<size_t>(i * 10 + c)] = static_cast<float>(v);
    }
  }
  return ep;
}

double max_abs_diff(const NdArray<float>& a, const NdArray<float>& b) {
  EXPECT_EQ(a.shape, b.shape);
  double worst = 0;
  for (size_t i = 0; i < std::min(a.data.size(), b.data.size()); ++i) {
    worst = std::max(worst, static_cast<double>(std::abs(a.data[i] - b.data[i])));
  }
  return worst;
}

void expect_stream_equals_offline(const Episode& ep, const TactileTransformConfig& config) {
  TactileEpisodeTransform offline(ep, config);
  TactileStream stream(config, ep.tactile_rate_hz, tactile_geometry(ep));
  const int64_t width = tactile_geometry(ep).values_per_sample();
  const auto ends = tactile_step_ends(ep);
  ASSERT_EQ(offline.num_steps(), static_cast<int64_t>(ends.size()));
  TactileStepOutput online, batch;
  int64_t start = 0;
  for (int64_t t = 0; t < offline.num_steps(); ++t) {
    const int64_t end = ends[static_cast<size_t>(t)];
    stream.push(ep.tactile.data.data() + start * width, end - start);
    start = end;
    stream.outputs(online);
    offline.step(t, batch);
    ASSERT_LE(max_abs_diff(online.scalograms, batch.scalograms), 1e-6) << "step " << t;
    ASSERT_LE(max_abs_diff(online.bandpassed, batch.bandpassed), 1e-6) << "step " << t;
    ASSERT_LE(max_abs_diff(online.sa_images, batch.sa_images), 1e-6) << "step " << t;
  }
  EXPECT_GT(stream.frames_completed(), config.num_frames);
}

TEST(TactileTransform, StreamEqualsOfflineWithDefaults) {
  const Episode ep = vibrating_episode(100, 1000.0);
  expect_stream_equals_offline(ep, TactileTransformConfig{});
}

TEST(TactileTransform, StreamEqualsOfflineWithOverlapMaxAndPerFrameNormalisation) {
  const Episode ep = vibrating_episode(80, 1000.0);
  TactileTransformConfig c;
  c.frame_hop_s = 0.128;
  c.aggregation = Aggregation::kMax;
  c.normalization = ScalogramNormalization::kPerFrame;
  c.num_scales = 40;  // resampled to 64 rows
  c.baseline_ut = std::vector<double>(10, 41.0);
  expect_stream_equals_offline(ep, c);
}

TEST(TactileTransform, StreamEqualsOfflineAt500HzWithTimestamps) {
  Episode ep = vibrating_episode(80, 500.0);
  ep.t.clear();
  for (int64_t t = 0; t < ep.num_steps(); ++t)
    ep.t.push_back(0.02 * static_cast<double>(t) + 0.0195);
  for (int64_t i = 0; i < ep.num_tactile_samples(); ++i) {
    ep.tactile_t.push_back(static_cast<double>(i) / 500.0);
  }
  TactileTransformConfig c;
  c.ra2_high_hz = 200.0;  // below Nyquist 250
  c.aggregation = Aggregation::kRms;
  expect_stream_equals_offline(ep, c);
  EXPECT_EQ(c.resolved(500.0).frame_samples(), 128);
}

/// Bands a sensor at `rate` can carry: the defaults, capped below Nyquist.
TactileTransformConfig bands_for(double rate) {
  TactileTransformConfig c;
  c.ra1_high_hz = std::min(c.ra1_high_hz, 0.4 * rate);
  c.ra2_high_hz = std::min(c.ra2_high_hz, 0.45 * rate);
  c.ra2_low_hz = std::min(c.ra2_low_hz, c.ra2_high_hz / 4);
  return c;
}

TEST(TactileTransform, EveryRateFrom100HzTo10kHzWorksWithJitteredTimestamps) {
  for (const double rate : {100.0, 200.0, 400.0, 833.0, 1000.0, 2000.0, 10000.0}) {
    SCOPED_TRACE("rate " + std::to_string(rate));
    TactileTransformConfig c = bands_for(rate);
    c.image_width = rate == 833.0 ? 16 : c.image_width;  // the estimator config's width
    const TactileTransformConfig resolved = c.resolved(rate);
    const int64_t ks = resolved.frame_samples();
    EXPECT_EQ(ks % c.image_width, 0);
    EXPECT_TRUE(fft_smooth(ks / c.image_width));
    if (c.frame_length_s * rate >= c.image_width) {
      EXPECT_LE(std::abs(static_cast<double>(ks) / rate - c.frame_length_s),
                0.25 * c.frame_length_s)
          << ks << " samples";
    } else {
      EXPECT_EQ(ks, c.image_width);  // one column per sample
    }
    // Enough steps for num_frames + 1 frames; samples jitter by up to +-30 % of a period.
    const auto steps = static_cast<int64_t>(
                           std::ceil(static_cast<double>((c.num_frames + 1) * ks) / rate * 50.0)) +
                       2;
    Episode ep = vibrating_episode(steps, rate);
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> jitter(-0.3, 0.3);
    ep.tactile_t.clear();
    for (int64_t i = 0; i < ep.num_tactile_samples(); ++i) {
      ep.tactile_t.push_back((static_cast<double>(i) + jitter(rng)) / rate);
    }
    const double last = ep.tactile_t.back();
    ep.t.clear();
    for (int64_t t = 1; t <= ep.num_steps(); ++t) {
      ep.t.push_back(last * static_cast<double>(t) / static_cast<double>(ep.num_steps()));
    }
    ASSERT_TRUE(validate_episode(ep).empty()) << format_problem("ep", validate_episode(ep)[0]);
    expect_stream_equals_offline(ep, c);
  }
}

/// An episode of a skin of sensors x taxels (x 3 axes when `axes` is 3): per value a DC level,
/// a press, a 60 Hz burst on the x axis, a 90 Hz burst on z, and noise.
Episode skin_episode(int64_t steps, double rate, int64_t sensors, int64_t taxels, int64_t axes) {
  Episode ep = test::make_episode(steps, rate, false);
  const int64_t n = ep.num_tactile_samples();
  std::vector<int64_t> shape = {n, sensors, taxels};
  if (axes == 3) shape.push_back(3);
  ep.tactile = NdArray<float>(shape);
  if (taxels != 1 && taxels != 5) {
    ep.tactile_layout_mm = NdArray<float>({taxels, 2});
    for (int64_t m = 0; m < taxels; ++m) {
      ep.tactile_layout_mm.data[static_cast<size_t>(2 * m)] = -7.0f + 4.7f * (m % 4);
      ep.tactile_layout_mm.data[static_cast<size_t>(2 * m + 1)] = -7.0f + 4.7f * (m / 4 % 4);
    }
  }
  std::mt19937_64 rng(9);
  std::normal_distribution<double> noise;
  const int64_t width = sensors * taxels * axes;
  for (int64_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / rate;
    for (int64_t c = 0; c < width; ++c) {
      const int64_t axis = c % axes;
      double v = (axes == 3 && axis < 2 ? 3.0 : 40.0) + 0.5 * static_cast<double>(c % 7);
      v += 0.05 * noise(rng);
      if (t > 0.5) v += 2.0 * static_cast<double>(1 + c % 3) / 3.0;
      if (t > 0.7 && t < 1.3 && axis == 0) v += 0.8 * std::sin(2 * M_PI * 60 * t + c);
      if (t > 1.0 && t < 1.6 && axis == axes - 1) v += 0.5 * std::sin(2 * M_PI * 90 * t + c);
      ep.tactile.data[static_cast<size_t>(i * width + c)] = static_cast<float>(v);
    }
  }
  return ep;
}

TEST(TactileSkins, EverySkinAndFeatureSettingStreamsAsItTransformsOffline) {
  struct Case {
    const char* name;
    int64_t sensors, taxels, axes;
    RaSource ra;
    AxisPooling axes_pooling;
    SaSource sa;
    SensorPooling pooling;
    int64_t groups, images;
  };
  const Case cases[] = {
      {"1 x 1 vibration", 1, 1, 1, RaSource::kMagnitude, AxisPooling::kPerAxis,
       SaSource::kMagnitude, SensorPooling::kPerSensor, 1, 1},
      {"1 x 5 x 3 per axis, normal SA", 1, 5, 3, RaSource::kAxes, AxisPooling::kPerAxis,
       SaSource::kNormal, SensorPooling::kPerSensor, 3, 1},
      {"1 x 5 x 3 across axes", 1, 5, 3, RaSource::kAxes, AxisPooling::kAcrossAxes,
       SaSource::kMagnitude, SensorPooling::kPerSensor, 1, 1},
      {"2 x 16 x 3 per axis", 2, 16, 3, RaSource::kAxes, AxisPooling::kPerAxis, SaSource::kNormal,
       SensorPooling::kPerSensor, 6, 2},
      {"2 x 16 x 3 pooled", 2, 16, 3, RaSource::kAxes, AxisPooling::kPerAxis, SaSource::kMagnitude,
       SensorPooling::kPooled, 3, 1},
      {"2 x 5 x 3 magnitudes", 2, 5, 3, RaSource::kMagnitude, AxisPooling::kPerAxis,
       SaSource::kMagnitude, SensorPooling::kPerSensor, 2, 2},
  };
  for (const Case& k : cases) {
    SCOPED_TRACE(k.name);
    const Episode ep = skin_episode(70, 1000.0, k.sensors, k.taxels, k.axes);
    TactileTransformConfig c;
    c.num_scales = 24;
    c.image_height = 24;
    c.image_width = 16;
    c.ra_source = k.ra;
    c.ra_axes = k.axes_pooling;
    c.sa_source = k.sa;
    c.sensors = k.pooling;
    const TactileGeometry g = tactile_geometry(ep);
    EXPECT_EQ(c.ra_groups(g), k.groups);
    EXPECT_EQ(c.sa_images(g), k.images);
    EXPECT_EQ(static_cast<int64_t>(c.ra_group_names(g).size()), k.groups);
    expect_stream_equals_offline(ep, c);
    const TactileStepOutput out = TactileEpisodeTransform(ep, c).step(69);
    EXPECT_EQ(out.scalograms.shape, (std::vector<int64_t>{k.groups * 2 * 4, 24, 16}));
    EXPECT_EQ(out.bandpassed.shape, (std::vector<int64_t>{k.groups, 2, 1024}));
    EXPECT_EQ(out.sa_images.shape, (std::vector<int64_t>{k.images, 32, 32}));
  }
}

/// The episode with one axis of each field vector as its only (1-axis) value.
Episode axis_only(const Episode& ep, int axis) {
  Episode out = ep;
  out.tactile = NdArray<float>({ep.tactile.dim(0), ep.tactile.dim(1), ep.tactile.dim(2)});
  for (size_t i = 0; i < out.tactile.data.size(); ++i) {
    out.tactile.data[i] = ep.tactile.data[3 * i + static_cast<size_t>(axis)];
  }
  return out;
}

TEST(TactileSkins, AnAxisGroupIsTheTransformOfThatAxisAlone) {
  const Episode ep = skin_episode(60, 400.0, 1, 5, 3);
  TactileTransformConfig per_axis;
  per_axis.ra2_high_hz = 180;
  per_axis.ra_source = RaSource::kAxes;
  per_axis.sa_source = SaSource::kNormal;
  const TactileStepOutput out = TactileEpisodeTransform(ep, per_axis).step(59);
  TactileTransformConfig magnitude = per_axis;
  magnitude.ra_source = RaSource::kMagnitude;
  magnitude.sa_source = SaSource::kMagnitude;
  const int64_t group_floats = out.scalograms.size() / 3, band_floats = out.bandpassed.size() / 3;
  for (int axis = 0; axis < 3; ++axis) {
    SCOPED_TRACE("axis " + std::to_string(axis));
    const TactileStepOutput alone =
        TactileEpisodeTransform(axis_only(ep, axis), magnitude).step(59);
    for (int64_t i = 0; i < group_floats; ++i) {
      ASSERT_EQ(out.scalograms.data[static_cast<size_t>(axis * group_floats + i)],
                alone.scalograms.data[static_cast<size_t>(i)]);
    }
    for (int64_t i = 0; i < band_floats; ++i) {
      ASSERT_EQ(out.bandpassed.data[static_cast<size_t>(axis * band_floats + i)],
                alone.bandpassed.data[static_cast<size_t>(i)]);
    }
    if (axis == 2) {
      EXPECT_EQ(out.sa_images.data, alone.sa_images.data);  // SA from the normal
    }
  }
}

TEST(TactileSkins, FieldVectorsWithMagnitudeFeaturesAreTheirMagnitudesTransformed) {
  // A version-1 file of field vectors reads as its magnitudes did before skins were data.
  const Episode vectors = skin_episode(60, 1000.0, 2, 5, 3);
  Episode magnitudes = vectors;
  magnitudes.tactile = tactile_magnitudes(vectors);
  const TactileStepOutput a = TactileEpisodeTransform(vectors, TactileTransformConfig{}).step(59);
  const TactileStepOutput b =
      TactileEpisodeTransform(magnitudes, TactileTransformConfig{}).step(59);
  EXPECT_EQ(a.scalograms.data, b.scalograms.data);
  EXPECT_EQ(a.bandpassed.data, b.bandpassed.data);
  EXPECT_EQ(a.sa_images.data, b.sa_images.data);
}

TEST(TactileSkins, APooledImageIsTheKdeOfEveryTaxel) {
  Episode ep = skin_episode(40, 1000.0, 2, 5, 1);
  ep.tactile_layout_mm = NdArray<float>({2, 5, 2});
  for (size_t i = 0; i < 20; ++i) ep.tactile_layout_mm.data[i] = -6.0f + 0.6f * i;
  TactileTransformConfig c;
  c.sensors = SensorPooling::kPooled;
  const TactileStepOutput pooled = TactileEpisodeTransform(ep, c).step(39);
  c.sensors = SensorPooling::kPerSensor;
  const TactileStepOutput each = TactileEpisodeTransform(ep, c).step(39);
  ASSERT_EQ(pooled.sa_images.size(), 32 * 32);
  for (size_t i = 0; i < 32 * 32; ++i) {  // KDE is linear in the taxels
    ASSERT_NEAR(pooled.sa_images.data[i], each.sa_images.data[i] + each.sa_images.data[1024 + i],
                1e-4);
  }
}

TEST(TactileSkins, SettingsThatDoNotFitTheSkinAreRefused) {
  using test::expect_error;
  const Episode single = skin_episode(20, 1000.0, 1, 1, 1);
  TactileTransformConfig c;
  c.ra_source = RaSource::kAxes;
  expect_error([&] { TactileEpisodeTransform(single, c); },
               {"episode: tactile.ra_source: expected \"magnitude\" for a skin of 1 axis (the skin "
                "is 1 sensor (sensor_0) x 1 taxel, 1 axis), found \"axes\""});
  c = TactileTransformConfig{};
  c.sa_source = SaSource::kNormal;
  expect_error([&] { TactileEpisodeTransform(single, c); }, {"tactile.sa_source", "\"normal\""});
  c = TactileTransformConfig{};
  c.baseline_ut = std::vector<double>(10, 1.0);
  expect_error([&] { TactileEpisodeTransform(single, c); },
               {"tactile.baseline_ut: expected 1 calibration values (sensor-major [1, 1])",
                "found 10 values"});
  const auto parse = [](const char* key, const char* value) {
    return [=] {
      parse_fields<TactileTransformConfig>(JsonFields(Json{{key, value}}, "tactile", "cfg.json"));
    };
  };
  expect_error(parse("ra_source", "shear"), {"tactile.ra_source", "\"magnitude\" or \"axes\""});
  expect_error(parse("sensors", "both"), {"tactile.sensors", "\"per_sensor\" or \"pooled\""});
}

TEST(TactileTransform, ShapesAndChannelOrderFollowTheDocs) {
  const Episode ep = vibrating_episode(70, 1000.0);
  TactileTransformConfig c;
  TactileEpisodeTransform offline(ep, c);
  const auto out = offline.step(69);
  EXPECT_EQ(out.scalograms.shape, (std::vector<int64_t>{16, 64, 64}));
  EXPECT_EQ(out.bandpassed.shape, (std::vector<int64_t>{2, 2, 1024}));
  EXPECT_EQ(out.sa_images.shape, (std::vector<int64_t>{2, 32, 32}));
  EXPECT_EQ(offline.config().frame_samples(), 256);
  EXPECT_EQ(offline.config().scalogram_channels(offline.geometry()), 16);
}

/// The newest frame of (sensor, band) recomputed from the definition: each magnetometer's
/// window minus its mean, |W| at the column centres, aggregated, log1p, fixed normalisation.
TEST(TactileTransform, NewestFrameMatchesItsDefinition) {
  const Episode ep = vibrating_episode(60, 1000.0);  // 1200 samples: 4 frames, newest ends 1024
  TactileTransformConfig c = TactileTransformConfig{}.resolved(1000.0);
  TactileEpisodeTransform offline(ep, c);
  const auto out = offline.step(59);
  const int64_t end = 1024, lw = c.cwt_window_samples();
  for (int sensor = 0; sensor < 2; ++sensor) {
    for (int band = 0; band < 2; ++band) {
      CwtSpec spec{1000.0, band == 0 ? 5.0 : 20.0, band == 0 ? 150.0 : 200.0, 64, 6.0};
      Cwt cwt(spec, lw, {static_cast<double>(lw - 256) + 1.5, 4, 64});
      std::vector<float> agg(64 * 64, 0.0f), mag(64 * 64);
      for (int m = 0; m < 5; ++m) {
        std::vector<float> x(static_cast<size_t>(lw));
        double mean = 0;
        for (int64_t i = 0; i < lw; ++i) {
          x[static_cast<size_t>(i)] =
              ep.tactile.data[static_cast<size_t>((end - lw + i) * 10 + sensor * 5 + m)];
          mean += x[static_cast<size_t>(i)];
        }
        mean /= static_cast<double>(lw);
        for (float& v : x) v -= static_cast<float>(mean);
        cwt.magnitude(x.data(), mag.data());
        for (size_t i = 0; i < agg.size(); ++i) agg[i] += mag[i] / 5.0f;
      }
      const float* got = out.scalograms.data.data() + ((sensor * 2 + band) * 4 + 3) * 64 * 64;
      double worst = 0;
      for (size_t i = 0; i < agg.size(); ++i) {
        worst = std::max(worst, std::abs(std::log1p(static_cast<double>(agg[i])) - got[i]));
      }
      EXPECT_LE(worst, 1e-5) << "sensor " << sensor << " band " << band;
    }
  }
}

TEST(TactileTransform, FramesAreReusedAndShiftThroughTheStack) {
  const Episode ep = vibrating_episode(80, 1000.0);
  TactileStream stream(TactileTransformConfig{}, 1000.0);
  TactileStepOutput before, after;
  const float zero = 0.0f;  // log1p(0) with fixed mean 0, std 1
  stream.push(ep.tactile.data.data(), 255);
  stream.outputs(before);
  EXPECT_EQ(stream.frames_completed(), 0);
  for (float v : before.scalograms.data) ASSERT_EQ(v, zero);
  stream.push(ep.tactile.data.data() + 255 * 10, 1);
  EXPECT_EQ(stream.frames_completed(), 1);
  stream.push(ep.tactile.data.data() + 256 * 10, 256);
  stream.outputs(before);
  EXPECT_EQ(stream.frames_completed(), 2);
  stream.push(ep.tactile.data.data() + 512 * 10, 256);
  stream.outputs(after);
  const int64_t fw = 64 * 64;
  for (int sb = 0; sb < 4; ++sb) {
    // Old slot 3 (newest) is new slot 2, bit for bit.
    const float* newest_before = before.scalograms.data.data() + (sb * 4 + 3) * fw;
    const float* same_after = after.scalograms.data.data() + (sb * 4 + 2) * fw;
    for (int64_t i = 0; i < fw; ++i) ASSERT_EQ(newest_before[i], same_after[i]);
  }
  // Pushing no samples changes nothing.
  stream.push(ep.tactile.data.data(), 0);
  TactileStepOutput again;
  stream.outputs(again);
  EXPECT_EQ(max_abs_diff(again.scalograms, after.scalograms), 0.0);
  stream.reset();
  EXPECT_EQ(stream.samples_seen(), 0);
  EXPECT_EQ(stream.frames_completed(), 0);
}

TEST(TactileTransform, BandpassedSeriesIsTheCausalFilterOfTheMagnetometerMean) {
  const Episode ep = vibrating_episode(70, 1000.0);
  TactileEpisodeTransform offline(ep, TactileTransformConfig{});
  const auto out = offline.step(69);  // 1400 samples seen, last 1024 returned
  for (int sensor = 0; sensor < 2; ++sensor) {
    for (int band = 0; band < 2; ++band) {
      SosFilter filter(
          butter_bandpass(4, band == 0 ? 5.0 : 20.0, band == 0 ? 150.0 : 200.0, 1000.0));
      std::vector<double> y;
      for (int64_t i = 0; i < 1400; ++i) {
        double mean = 0;
        for (int m = 0; m < 5; ++m)
          mean += ep.tactile.data[static_cast<size_t>(i * 10 + sensor * 5 + m)];
        mean /= 5;
        if (i == 0) filter.reset_steady(mean);
        y.push_back(filter.process_one(mean));
      }
      const float* got = out.bandpassed.data.data() + (sensor * 2 + band) * 1024;
      for (int64_t i = 0; i < 1024; ++i) ASSERT_NEAR(got[i], y[static_cast<size_t>(376 + i)], 1e-5);
    }
  }
  // Early steps are zero-padded in front.
  const auto early = offline.step(2);  // 60 samples
  EXPECT_EQ(early.bandpassed.data[0], 0.0f);
  EXPECT_EQ(early.bandpassed.data[1024 - 61], 0.0f);
}

TEST(TactileTransform, SeriesLengthResamplesTheHistoryLinearly) {
  // One input shape at every rate: the 1024 samples of the history become 64 points, each the
  // linear interpolation of the samples at j * 1023 / 63 (the newest last), streamed or not.
  const Episode ep = vibrating_episode(70, 1000.0);
  TactileTransformConfig config;
  const auto whole = TactileEpisodeTransform(ep, config).step(69);
  config.series_length = 64;
  const auto points = TactileEpisodeTransform(ep, config).step(69);
  ASSERT_EQ(points.bandpassed.shape, (std::vector<int64_t>{2, 2, 64}));
  for (int64_t fb = 0; fb < 4; ++fb) {
    for (int64_t j = 0; j < 64; ++j) {
      const double x = static_cast<double>(j) * 1023.0 / 63.0;
      const auto i = static_cast<size_t>(x);
      const float* w = whole.bandpassed.data.data() + fb * 1024;
      const double expected =
          i + 1 < 1024 ? w[i] + (x - static_cast<double>(i)) * (w[i + 1] - w[i]) : w[i];
      ASSERT_NEAR(points.bandpassed.data[static_cast<size_t>(fb * 64 + j)], expected, 1e-4)
          << fb << " " << j;
    }
  }
  expect_stream_equals_offline(ep, config);
  for (const double rate : {400.0, 2000.0}) {
    const Episode other = vibrating_episode(70, rate);
    TactileTransformConfig at_rate = config;
    at_rate.ra2_high_hz = 0.45 * rate;
    EXPECT_EQ(TactileEpisodeTransform(other, at_rate).step(69).bandpassed.shape,
              points.bandpassed.shape)
        << rate;
  }
  config.series_length = -1;
  test::expect_error([&] { config.validate("cfg.json"); }, {"tactile.series_length", ">= 0", "-1"});
}

TEST(TactileTransform, SaImageIsTheKdeOfRecentMeanMinusBaseline) {
  const Episode ep = vibrating_episode(50, 1000.0);
  TactileTransformConfig c;
  TactileEpisodeTransform offline(ep, c);
  const auto out = offline.step(49);  // 1000 samples seen
  const auto& layout = default_tactile_layout_mm();
  std::vector<float> positions;
  for (const auto& p : layout) positions.insert(positions.end(), {p[0], p[1]});
  KdeImager imager(positions, {32, 32, -10, 10, -10, 10, 3.0});
  for (int sensor = 0; sensor < 2; ++sensor) {
    float v[5];
    for (int m = 0; m < 5; ++m) {
      const int ch = sensor * 5 + m;
      double recent = 0, base = 0;
      for (int i = 980; i < 1000; ++i) recent += ep.tactile.data[static_cast<size_t>(i * 10 + ch)];
      for (int i = 0; i < 100; ++i) base += ep.tactile.data[static_cast<size_t>(i * 10 + ch)];
      v[m] = static_cast<float>(recent / 20 - base / 100);
    }
    std::vector<float> img(32 * 32);
    imager.image(v, img.data());
    for (size_t i = 0; i < img.size(); ++i) {
      ASSERT_NEAR(out.sa_images.data[static_cast<size_t>(sensor) * 1024 + i], img[i], 1e-5);
    }
  }
}

TEST(TactileTransform, ConfigJsonRoundTripsAndRefusesUnknownKeys) {
  TactileTransformConfig c;
  c.num_scales = 32;
  c.aggregation = Aggregation::kRms;
  c.sa_layout_mm = {0, 0, 1, 1, 2, 2, 3, 3, 4, 4};
  const Json j = to_json(c);
  const auto back = parse_fields<TactileTransformConfig>(JsonFields(j, "tactile", "cfg.json"));
  EXPECT_EQ(to_json(back), j);
  Json bad = j;
  bad["num_scale"] = 3;
  try {
    parse_fields<TactileTransformConfig>(JsonFields(bad, "tactile", "cfg.json"));
    ADD_FAILURE() << "unknown key accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("num_scale"), std::string::npos) << e.what();
  }
}

using test::expect_error;

TEST(TactileTransformErrors, NameTheSettingAndValue) {
  auto with = [](auto edit) {
    TactileTransformConfig c;
    edit(c);
    return c;
  };
  auto check = [&](auto edit, std::vector<std::string> fragments, double rate = 1000.0) {
    const TactileTransformConfig c = with(edit);
    expect_error([&] { c.resolved(rate, "cfg.json"); }, fragments);
  };
  check([](auto& c) { c.ra2_high_hz = 500; },
        {"cfg.json", "tactile.ra2_high_hz", "Nyquist", "500"});
  check([](auto&) {},
        {"cfg.json: tactile.ra2_high_hz: expected the RA2 band (20-200 Hz)", "400 Hz tactile rate",
         "highest valid edge is just under 200 Hz", "found 200 Hz"},
        400.0);
  check([](auto& c) { c.ra1_low_hz = 150; }, {"tactile.ra1_low_hz", "150"});
  check([](auto& c) { c.ra2_low_hz = 0; }, {"tactile.ra2_low_hz", "0"});
  check([](auto& c) { c.tactile_rate_hz = -5; }, {"tactile.tactile_rate_hz", "-5"});
  check([](auto& c) { c.tactile_rate_hz = 500; }, {"tactile.tactile_rate_hz", "1000", "500"});
  check([](auto&) {}, {"tactile.tactile_rate_hz", "0"}, 0.0);
  check([](auto& c) { c.cwt_window_s = 0.256; }, {"tactile.cwt_window_s", "382 samples", "0.256"});
  check([](auto& c) { c.frame_length_s = 0; }, {"tactile.frame_length_s", "0"});
  check([](auto& c) { c.frame_hop_s = -1; }, {"tactile.frame_hop_s", "-1"});
  check([](auto& c) { c.num_frames = 0; }, {"tactile.num_frames", "0"});
  check([](auto& c) { c.num_scales = 0; }, {"tactile.num_scales", "0"});
  check([](auto& c) { c.omega0 = 0; }, {"tactile.omega0", "0"});
  check([](auto& c) { c.image_height = 0; }, {"tactile.image_height", "0"});
  check([](auto& c) { c.image_width = 0; }, {"tactile.image_width", "0"});
  // A mode that names no enum value is refused when read.
  const auto parse = [](const char* key, const char* value) {
    return [=] {
      parse_fields<TactileTransformConfig>(JsonFields(Json{{key, value}}, "tactile", "cfg.json"));
    };
  };
  expect_error(parse("aggregation", "median"),
               {"cfg.json: tactile.aggregation: expected one of \"mean\", \"max\", \"rms\"",
                "found \"median\""});
  expect_error(parse("normalization", "minmax"),
               {"tactile.normalization", "\"fixed\" or \"per_frame\"", "minmax"});
  check([](auto& c) { c.scalogram_log_ref = 0; }, {"tactile.scalogram_log_ref", "0"});
  check([](auto& c) { c.scalogram_std = 0; }, {"tactile.scalogram_std", "0"});
  check([](auto& c) { c.bandpass_order = 0; }, {"tactile.bandpass_order", "0"});
  check([](auto& c) { c.sa_height = 0; }, {"tactile.sa_height", "0"});
  check([](auto& c) { c.sa_width = -2; }, {"tactile.sa_width", "-2"});
  check([](auto& c) { c.sa_extent_mm = {1, 2, 3}; }, {"tactile.sa_extent_mm", "3 numbers"});
  check([](auto& c) { c.sa_extent_mm = {2, 1, 0, 1}; }, {"tactile.sa_extent_mm", "xmin < xmax"});
  check([](auto& c) { c.sa_extent_mm = {0, 1, 5, 1}; }, {"tactile.sa_extent_mm", "ymin < ymax"});
  check([](auto& c) { c.sa_sigma_mm = 0; }, {"tactile.sa_sigma_mm", "0"});

  check([](auto& c) { c.sa_window_s = 0; }, {"tactile.sa_window_s", "0"});
  check([](auto& c) { c.baseline_window_s = 0; }, {"tactile.baseline_window_s", "0"});

  check([](auto& c) { c.cwt_window_s = 0.1; }, {"tactile.cwt_window_s", "frame_length_s"});

  Episode no_tactile = test::make_episode(10, 0.0, false);
  expect_error([&] { TactileEpisodeTransform(no_tactile, TactileTransformConfig{}); },
               {"tactile", "none"});
  const Episode ep = vibrating_episode(10, 1000.0);
  TactileEpisodeTransform offline(ep, TactileTransformConfig{});
  expect_error([&] { offline.step(10); }, {"step", "10"});
  expect_error([&] { offline.step(-1); }, {"step", "-1"});
  TactileStream stream(TactileTransformConfig{}, 1000.0);
  expect_error(
      [&] {
        stream.push(NdArray<float>({3, 5, 2}));
      },
      {"expected [n, 2, 5] (2 sensors", "found [3, 5, 2]"});
  TactileTransformConfig seven_taxels;
  seven_taxels.sa_layout_mm = std::vector<double>(14, 0.0);
  expect_error([&] { TactileStream(seven_taxels, 1000.0); },
               {"tactile stream: tactile.sa_layout_mm: expected 10 numbers (x, y per taxel)",
                "the skin is 2 sensors (sensor_0, sensor_1) x 5 taxels, 1 axis", "14 numbers"});
}

}  // namespace
}  // namespace craft::signals
