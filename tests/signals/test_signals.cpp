// CWT against a direct-sum reference and its analytic amplitude, Butterworth golden values and
// response, the KDE against its formula, .npy round trips and refusals.

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <fstream>
#include <random>

#include "core/error.h"
#include "core/fs.h"
#include "core/npy.h"
#include "signals/butterworth.h"
#include "signals/cwt.h"
#include "signals/kde.h"
#include "test_util.h"

namespace craft::signals {
namespace {

using test::TempDir;

/// W(s, b) = s^-1/2 sum_n x[n] conj(psi((n - b)/s)), summed over the whole signal in double.
std::complex<double> direct_cwt(const std::vector<float>& x, double s, double b, double omega0) {
  std::complex<double> sum = 0;
  const double norm = std::pow(M_PI, -0.25) / std::sqrt(s);
  for (size_t n = 0; n < x.size(); ++n) {
    const double t = (static_cast<double>(n) - b) / s;
    if (std::abs(t) > 40) continue;  // exp(-800): exactly zero in double
    sum += static_cast<double>(x[n]) * norm * std::exp(-0.5 * t * t) *
           std::complex<double>(std::cos(omega0 * t), -std::sin(omega0 * t));
  }
  return sum;
}

std::vector<float> make_signal(const std::string& kind, int64_t n, double fs, uint64_t seed) {
  std::vector<float> x(static_cast<size_t>(n));
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise;
  for (int64_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / fs;
    double v = 0;
    if (kind == "tones") {
      v = std::sin(2 * M_PI * 8 * t) + 0.5 * std::cos(2 * M_PI * 47 * t) +
          0.25 * std::sin(2 * M_PI * 140 * t + 0.3);
    } else if (kind == "chirp") {
      const double duration = static_cast<double>(n) / fs;
      v = std::cos(2 * M_PI * (5 * t + 0.5 * (150 - 5) / duration * t * t));
    } else {
      v = noise(rng);
    }
    x[static_cast<size_t>(i)] = static_cast<float>(v);
  }
  return x;
}

/// Max over rows of (max |error| in the row) / (max |W| in the row). Integer column positions
/// use a tabulated wavelet (exactly the direct sum, without a trig call per term).
double worst_row_error(Cwt& cwt, const std::vector<float>& x, const CwtColumns& columns,
                       int64_t column_stride) {
  std::vector<float> out(static_cast<size_t>(cwt.num_scales() * cwt.num_columns()));
  cwt.magnitude(x.data(), out.data());
  const auto n = static_cast<int64_t>(x.size());
  const double frac = columns.offset - std::floor(columns.offset);
  double worst = 0;
  for (int64_t i = 0; i < cwt.num_scales(); ++i) {
    const double s = cwt.scales()[static_cast<size_t>(i)];
    // table[d + n] = conj(psi((d - frac)/s)) / sqrt(s), for d = m - floor(b).
    std::vector<std::complex<double>> table(static_cast<size_t>(2 * n + 1));
    for (int64_t d = -n; d <= n; ++d) {
      const double t = (static_cast<double>(d) - frac) / s;
      table[static_cast<size_t>(d + n)] =
          std::pow(M_PI, -0.25) / std::sqrt(s) * std::exp(-0.5 * t * t) *
          std::complex<double>(std::cos(6.0 * t), -std::sin(6.0 * t));
    }
    double row_max = 0, err = 0;
    for (int64_t j = 0; j < cwt.num_columns(); j += column_stride) {
      const auto b0 = static_cast<int64_t>(std::floor(columns.offset)) + j * columns.hop;
      std::complex<double> w = 0;
      for (int64_t m = 0; m < n; ++m)
        w +=
            static_cast<double>(x[static_cast<size_t>(m)]) * table[static_cast<size_t>(m - b0 + n)];
      const double ref = std::abs(w);
      row_max = std::max(row_max, ref);
      err = std::max(err, std::abs(ref - out[static_cast<size_t>(i * cwt.num_columns() + j)]));
    }
    worst = std::max(worst, err / row_max);
  }
  return worst;
}

TEST(Cwt, MatchesDirectSumOnTonesChirpsAndNoise) {
  for (const std::string kind : {"tones", "chirp", "noise"}) {
    for (int64_t n : {1024, 700}) {
      CwtSpec spec{1000.0, 5.0, 150.0, 12, 6.0};
      Cwt cwt(spec, n);
      EXPECT_LE(worst_row_error(cwt, make_signal(kind, n, 1000.0, 7), {}, 3), 1e-3)
          << kind << " N=" << n;
    }
  }
}

TEST(Cwt, MatchesDirectSumNearNyquist) {
  // RA2 at 500 Hz: the 200 Hz wavelet's spectrum is cut at Nyquist; the sampled wavelet's
  // aliased copies are in the kernel, so the FFT result is still the direct sum.
  CwtSpec spec{500.0, 20.0, 200.0, 9, 6.0};
  Cwt cwt(spec, 512);
  EXPECT_LE(worst_row_error(cwt, make_signal("noise", 512, 500.0, 3), {}, 2), 1e-3);
}

TEST(Cwt, FoldedColumnsMatchDirectSumAtFractionalPositions) {
  CwtSpec spec{1000.0, 5.0, 150.0, 10, 6.0};
  const CwtColumns columns{768 + 1.5, 4, 64};
  Cwt cwt(spec, 1024, columns);
  EXPECT_EQ(cwt.num_columns(), 64);
  EXPECT_LE(worst_row_error(cwt, make_signal("chirp", 1024, 1000.0, 1), columns, 1), 1e-3);
  EXPECT_LE(worst_row_error(cwt, make_signal("noise", 1024, 1000.0, 2), columns, 1), 1e-3);
}

TEST(Cwt, ColumnHopsWithOddFactorsMatchDirectSum) {
  // Hops with factors 3 and 5 once sent the FFT-size search into an endless loop; the tactile
  // config accepts any hop.
  CwtSpec spec{1000.0, 5.0, 150.0, 8, 6.0};
  for (int64_t hop : {3, 5, 6, 15, 25}) {
    const CwtColumns columns{100.0, hop, 700 / hop};
    Cwt cwt(spec, 1024, columns);
    EXPECT_EQ(cwt.num_columns(), 700 / hop);
    EXPECT_LE(worst_row_error(cwt, make_signal("noise", 1024, 1000.0, 4), columns, 1), 1e-3)
        << "hop " << hop;
  }
}

TEST(Cwt, NearestSmoothHopHasNoPrimeFactorAboveFive) {
  EXPECT_TRUE(fft_smooth(1));
  EXPECT_TRUE(fft_smooth(3600));
  EXPECT_FALSE(fft_smooth(0));
  EXPECT_FALSE(fft_smooth(13));
  EXPECT_FALSE(fft_smooth(14));
  EXPECT_EQ(nearest_fft_smooth(0.4), 1);
  EXPECT_EQ(nearest_fft_smooth(4.0), 4);
  EXPECT_EQ(nearest_fft_smooth(7.0), 6);  // a tie goes to the smaller
  EXPECT_EQ(nearest_fft_smooth(13.33), 12);
  EXPECT_EQ(nearest_fft_smooth(13.6), 15);
  EXPECT_EQ(nearest_fft_smooth(1000.4), 1000);
  for (int n = 1; n < 2000; ++n) {
    const int64_t h = nearest_fft_smooth(n + 0.3);
    ASSERT_TRUE(fft_smooth(h));
    ASSERT_LE(std::abs(static_cast<double>(h) - n - 0.3), 0.26 * n + 1) << n;
  }
}

TEST(Cwt, ComplexOutputIsTheConjugateCorrelation) {
  CwtSpec spec{1000.0, 10.0, 100.0, 4, 6.0};
  Cwt cwt(spec, 600);
  const auto x = make_signal("tones", 600, 1000.0, 0);
  std::vector<std::complex<float>> w(static_cast<size_t>(4 * 600));
  cwt.transform(x.data(), w.data());
  for (int64_t i = 0; i < 4; ++i) {
    double row_max = 0, err = 0;
    for (int64_t b = 0; b < 600; b += 5) {
      const auto ref =
          direct_cwt(x, cwt.scales()[static_cast<size_t>(i)], static_cast<double>(b), 6.0);
      row_max = std::max(row_max, std::abs(ref));
      const std::complex<double> got(w[static_cast<size_t>(i * 600 + b)]);
      err = std::max(err, std::abs(ref - got));
    }
    EXPECT_LE(err / row_max, 1e-3) << "row " << i;
  }
}

TEST(Cwt, UnitCosineHasTheAnalyticAmplitudeAtItsScale) {
  const double fs = 1000.0;
  CwtSpec spec{fs, 5.0, 150.0, 3, 6.0};  // 5, 27.4, 150 Hz
  const int64_t n = 4096;
  Cwt cwt(spec, n);
  for (int64_t i = 0; i < 3; ++i) {
    const double f = cwt.frequencies_hz()[static_cast<size_t>(i)];
    const double s = cwt.scales()[static_cast<size_t>(i)];
    std::vector<float> x(static_cast<size_t>(n));
    for (int64_t k = 0; k < n; ++k)
      x[static_cast<size_t>(k)] = static_cast<float>(std::cos(2 * M_PI * f * k / fs));
    std::vector<float> out(static_cast<size_t>(3 * n));
    cwt.magnitude(x.data(), out.data());
    const double expected = std::sqrt(s) * std::pow(M_PI, -0.25) * std::sqrt(2 * M_PI) / 2;
    EXPECT_NEAR(out[static_cast<size_t>(i * n + n / 2)] / expected, 1.0, 1e-3) << f << " Hz";
  }
}

TEST(Cwt, FrequenciesAreLogSpacedAscendingInclusive) {
  const auto f = cwt_frequencies_hz({1000.0, 5.0, 150.0, 64, 6.0});
  ASSERT_EQ(f.size(), 64u);
  EXPECT_DOUBLE_EQ(f.front(), 5.0);
  EXPECT_DOUBLE_EQ(f.back(), 150.0);
  for (size_t i = 1; i < f.size(); ++i) {
    EXPECT_GT(f[i], f[i - 1]);
    EXPECT_NEAR(f[i] / f[i - 1], std::pow(30.0, 1.0 / 63), 1e-12);
  }
  EXPECT_NEAR(cwt_scale_samples(5.0, 1000.0, 6.0), 6000 / (2 * M_PI * 5), 1e-12);
}

TEST(Cwt, PlainBaselineAgreesWithBandLimited) {
  CwtSpec spec{1000.0, 5.0, 150.0, 64, 6.0};
  const auto x = make_signal("noise", 1024, 1000.0, 11);
  Cwt fast(spec, 1024);
  CwtPlainFft plain(spec, 1024);
  std::vector<float> a(64 * 1024), b(64 * 1024);
  fast.magnitude(x.data(), a.data());
  plain.magnitude(x.data(), b.data());
  for (int64_t i = 0; i < 64; ++i) {
    float row_max = 0, err = 0;
    for (int64_t j = 0; j < 1024; ++j) {
      row_max = std::max(row_max, b[static_cast<size_t>(i * 1024 + j)]);
      err = std::max(err, std::abs(a[static_cast<size_t>(i * 1024 + j)] -
                                   b[static_cast<size_t>(i * 1024 + j)]));
    }
    EXPECT_LE(err / row_max, 1e-4) << "row " << i;
  }
}

TEST(Cwt, BatchShapes) {
  NdArray<float> one({300});
  EXPECT_EQ(cwt_magnitude(one, {1000.0, 10.0, 100.0, 5, 6.0}).shape,
            (std::vector<int64_t>{5, 300}));
  NdArray<float> batch({3, 300});
  batch.data = make_signal("noise", 900, 1000.0, 5);
  const auto out = cwt_magnitude(batch, {1000.0, 10.0, 100.0, 5, 6.0});
  EXPECT_EQ(out.shape, (std::vector<int64_t>{3, 5, 300}));
  // Each batch row is transformed on its own.
  NdArray<float> row1({300});
  row1.data.assign(batch.data.begin() + 300, batch.data.begin() + 600);
  const auto single = cwt_magnitude(row1, {1000.0, 10.0, 100.0, 5, 6.0});
  for (size_t i = 0; i < single.data.size(); ++i)
    EXPECT_FLOAT_EQ(single.data[i], out.data[1500 + i]);
  EXPECT_THROW(cwt_magnitude(NdArray<float>({2, 2, 300}), {1000.0, 10.0, 100.0, 5, 6.0}), Error);
}

using test::expect_error;

TEST(CwtErrors, NameTheSettingAndValue) {
  expect_error([] { Cwt({1000.0, 150.0, 150.0, 8, 6.0}, 1024); }, {"fmin_hz", "150"});
  expect_error([] { Cwt({1000.0, 200.0, 150.0, 8, 6.0}, 1024); }, {"fmin_hz", "200"});
  expect_error([] { Cwt({1000.0, 5.0, 500.0, 8, 6.0}, 1024); }, {"fmax_hz", "Nyquist", "500"});
  expect_error([] { Cwt({1000.0, 5.0, 600.0, 8, 6.0}, 1024); }, {"fmax_hz", "600"});
  expect_error([] { Cwt({0.0, 5.0, 150.0, 8, 6.0}, 1024); }, {"fs_hz", "0"});
  expect_error([] { Cwt({-10.0, 5.0, 150.0, 8, 6.0}, 1024); }, {"fs_hz", "-10"});
  expect_error([] { Cwt({1000.0, 0.0, 150.0, 8, 6.0}, 1024); }, {"fmin_hz", "0"});
  expect_error([] { Cwt({1000.0, 5.0, 150.0, 0, 6.0}, 1024); }, {"num_scales", "0"});
  expect_error([] { Cwt({1000.0, 5.0, 150.0, 8, -1.0}, 1024); }, {"omega0", "-1"});
  // The 5 Hz wavelet at 1 kHz needs 2 * 191 = 382 samples.
  expect_error([] { Cwt({1000.0, 5.0, 150.0, 8, 6.0}, 256); }, {"window", "382", "256", "5 Hz"});
  EXPECT_NO_THROW(Cwt({1000.0, 5.0, 150.0, 8, 6.0}, 382));
  expect_error([] { Cwt({1000.0, 5.0, 150.0, 8, 6.0}, 1024, {0.0, 0, -1}); }, {"columns.hop", "0"});
  expect_error(
      [] {
        Cwt({1000.0, 5.0, 150.0, 8, 6.0}, 1024, {2000.0, 1, -1});
      },
      {"columns.offset", "2000"});
  expect_error(
      [] {
        Cwt({1000.0, 5.0, 150.0, 8, 6.0}, 1024, {0.0, 4, 300});
      },
      {"columns.count", "300"});
}

TEST(Butterworth, GoldenRowAndResponseEdges) {
  // scipy.signal.butter(4, [5, 150], 'bandpass', fs=500, output='sos')[0].
  const Sos sos = butter_bandpass(4, 5.0, 150.0, 500.0);
  ASSERT_EQ(sos.size(), 4u);
  const Section golden = {0.15008712507227710, 0.30017425014455420, 0.15008712507227710, 1.0,
                          0.289475363538015,   0.06256363300540588};
  for (size_t i = 0; i < 6; ++i) EXPECT_NEAR(sos[0][i], golden[i], 1e-13) << i;
  // |H| = 1/sqrt(2) at both edges.
  auto gain = [&](double f) {
    const std::complex<double> z = std::exp(std::complex<double>(0, -2 * M_PI * f / 500.0));
    std::complex<double> h = 1.0;
    for (const Section& s : sos) {
      h *= (s[0] + s[1] * z + s[2] * z * z) / (s[3] + s[4] * z + s[5] * z * z);
    }
    return std::abs(h);
  };
  EXPECT_NEAR(gain(5.0), 1 / std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(gain(150.0), 1 / std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(gain(std::sqrt(5.0 * 150.0) * 1.3), 1.0, 0.01);
  EXPECT_LT(gain(0.5), 1e-3);
}

TEST(Butterworth, SteadyStateStartHasNoTransientOnConstantInput) {
  SosFilter filter(butter_bandpass(4, 20.0, 200.0, 1000.0));
  filter.reset_steady(50.0);
  double worst = 0;
  for (int i = 0; i < 200; ++i) worst = std::max(worst, std::abs(filter.process_one(50.0)));
  EXPECT_LT(worst, 1e-9);
  // From zero state, the same input rings.
  filter.reset();
  worst = 0;
  for (int i = 0; i < 200; ++i) worst = std::max(worst, std::abs(filter.process_one(50.0)));
  EXPECT_GT(worst, 1.0);
}

TEST(Butterworth, ChunkedFilteringEqualsOneShot) {
  const Sos sos = butter_bandpass(4, 5.0, 150.0, 1000.0);
  const auto xf = make_signal("noise", 500, 1000.0, 4);
  const std::vector<double> x(xf.begin(), xf.end());
  const auto once = sosfilt(sos, x);
  SosFilter filter(sos);
  std::vector<double> y(x.size());
  for (size_t start = 0; start < x.size(); start += 37) {
    const auto n = static_cast<int64_t>(std::min<size_t>(37, x.size() - start));
    filter.process(x.data() + start, y.data() + start, n);
  }
  for (size_t i = 0; i < x.size(); ++i) EXPECT_DOUBLE_EQ(y[i], once[i]);
}

TEST(ButterworthErrors, NameTheSettingAndValue) {
  expect_error([] { butter_bandpass(4, 20.0, 500.0, 1000.0); }, {"high_hz", "Nyquist", "500"});
  expect_error([] { butter_bandpass(4, 20.0, 200.0, 400.0); }, {"high_hz", "200", "200"});
  expect_error([] { butter_bandpass(4, 150.0, 150.0, 1000.0); }, {"low_hz", "150"});
  expect_error([] { butter_bandpass(4, 0.0, 150.0, 1000.0); }, {"low_hz", "0"});
  expect_error([] { butter_bandpass(0, 5.0, 150.0, 1000.0); }, {"order", "0"});
  expect_error([] { butter_bandpass(4, 5.0, 150.0, 0.0); }, {"fs_hz", "0"});
  expect_error([] { butter_bandpass(4, 5.0, 150.0, -5.0); }, {"fs_hz", "-5"});
  const Sos sos = butter_bandpass(4, 5.0, 150.0, 1000.0);
  expect_error([&] { sosfiltfilt(sos, std::vector<double>(27, 1.0)); }, {"27", "padding"});
  EXPECT_NO_THROW(sosfiltfilt(sos, std::vector<double>(28, 1.0)));
  expect_error([] { parse_filter_mode("forward"); }, {"causal", "forward"});
}

TEST(Kde, MatchesItsFormula) {
  const std::vector<float> positions = {0, 0, 4, 0, -4, 0, 0, 4, 0, -4};
  KdeGrid grid;
  grid.height = 9;
  grid.width = 11;
  grid.xmin_mm = -8;
  grid.xmax_mm = 8;
  grid.ymin_mm = -6;
  grid.ymax_mm = 6;
  grid.sigma_mm = 2.5;
  KdeImager imager(positions, grid);
  const float values[5] = {3.0f, 1.0f, -0.5f, 0.25f, 2.0f};
  std::vector<float> img(99);
  imager.image(values, img.data());
  for (int iy = 0; iy < 9; ++iy) {
    for (int ix = 0; ix < 11; ++ix) {
      const double x = -8 + (ix + 0.5) * 16.0 / 11;
      const double y = -6 + (iy + 0.5) * 12.0 / 9;
      double ref = 0;
      for (int m = 0; m < 5; ++m) {
        const double dx = x - positions[2 * m], dy = y - positions[2 * m + 1];
        ref +=
            values[m] / (2 * M_PI * 2.5 * 2.5) * std::exp(-(dx * dx + dy * dy) / (2 * 2.5 * 2.5));
      }
      EXPECT_NEAR(img[static_cast<size_t>(iy * 11 + ix)], ref, 1e-6 * std::max(1.0, std::abs(ref)));
    }
  }
}

TEST(Kde, IntegratesToTheSumOfValuesOnAWideGrid) {
  KdeGrid grid{200, 200, -30, 30, -30, 30, 2.0};
  NdArray<float> positions({2, 2});
  positions.data = {-3, 1, 2, -2};
  NdArray<float> values({2, 2});
  values.data = {1.0f, 2.0f, 0.5f, -1.0f};
  const auto img = kde_images(positions, values, grid);
  ASSERT_EQ(img.shape, (std::vector<int64_t>{2, 200, 200}));
  const double cell = (60.0 / 200) * (60.0 / 200);
  double total0 = 0, total1 = 0;
  for (int i = 0; i < 40000; ++i) {
    total0 += img.data[static_cast<size_t>(i)] * cell;
    total1 += img.data[static_cast<size_t>(40000 + i)] * cell;
  }
  EXPECT_NEAR(total0, 3.0, 1e-3);
  EXPECT_NEAR(total1, -0.5, 1e-3);
}

TEST(KdeErrors, NameTheSettingAndValue) {
  const std::vector<float> p = {0, 0};
  expect_error([&] { KdeImager(p, {0, 4, -1, 1, -1, 1, 1}); }, {"height", "0"});
  expect_error([&] { KdeImager(p, {4, 4, 1, 1, -1, 1, 1}); }, {"xmin_mm", "1"});
  expect_error([&] { KdeImager(p, {4, 4, -1, 1, 2, 1, 1}); }, {"ymin_mm", "2"});
  expect_error([&] { KdeImager(p, {4, 4, -1, 1, -1, 1, 0}); }, {"sigma_mm", "0"});
  expect_error([&] { KdeImager({0, 0, 1}, {4, 4, -1, 1, -1, 1, 1}); }, {"positions", "3"});
  NdArray<float> positions({2, 3});
  expect_error([&] { kde_images(positions, NdArray<float>({2}), KdeGrid{}); },
               {"positions", "[2, 3]"});
  NdArray<float> good({2, 2});
  expect_error([&] { kde_images(good, NdArray<float>({3}), KdeGrid{}); }, {"values", "[3]"});
}

TEST(Npy, RoundTripsEveryDtypeAndShape) {
  TempDir dir;
  NdArray<float> f({2, 3, 4});
  for (size_t i = 0; i < f.data.size(); ++i) f.data[i] = 0.5f * static_cast<float>(i) - 3;
  write_npy(dir.file("f.npy"), f);
  const auto f2 = read_npy_float(dir.file("f.npy"));
  EXPECT_EQ(f2.shape, f.shape);
  EXPECT_EQ(f2.data, f.data);
  EXPECT_EQ(read_npy_header(dir.file("f.npy")).data_offset % 64, 0);

  NdArray<double> d({5});
  for (size_t i = 0; i < 5; ++i) d.data[i] = 1.0 / (1.0 + static_cast<double>(i));
  write_npy(dir.file("d.npy"), d);
  EXPECT_EQ(read_npy_double(dir.file("d.npy")).data, d.data);
  EXPECT_EQ(read_npy_header(dir.file("d.npy")).dtype, NpyDtype::kFloat64);
  const auto as_float = read_npy_float(dir.file("d.npy"));
  EXPECT_FLOAT_EQ(as_float.data[3], 0.25f);

  NdArray<uint8_t> u({3, 2});
  u.data = {0, 1, 2, 253, 254, 255};
  write_npy(dir.file("u.npy"), u);
  EXPECT_EQ(read_npy_uint8(dir.file("u.npy")).data, u.data);

  NdArray<float> empty_rows({0, 3});
  write_npy(dir.file("e.npy"), empty_rows);
  EXPECT_EQ(read_npy_float(dir.file("e.npy")).shape, (std::vector<int64_t>{0, 3}));
}

std::string npy_bytes(const std::string& header_dict, size_t data_bytes) {
  std::string header = header_dict;
  while ((10 + header.size() + 1) % 64 != 0) header.push_back(' ');
  header.push_back('\n');
  std::string bytes = std::string("\x93NUMPY\x01\x00", 8);
  bytes.push_back(static_cast<char>(header.size() & 0xff));
  bytes.push_back(static_cast<char>(header.size() >> 8));
  return bytes + header + std::string(data_bytes, '\0');
}

TEST(NpyErrors, NameTheFileFieldExpectedAndFound) {
  TempDir dir;
  auto put = [&](const std::string& name, const std::string& bytes) {
    write_file_atomic(dir.file(name), bytes);
    return dir.file(name);
  };
  const std::string ok = "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }";
  EXPECT_NO_THROW(read_npy_float(put("ok.npy", npy_bytes(ok, 24))));
  const auto missing = dir.file("absent.npy");
  expect_error([&] { read_npy_float(missing); }, {missing, "cannot open"});
  const auto magic = put("magic.npy", "not a numpy file at all");
  expect_error([&] { read_npy_float(magic); }, {magic, "magic"});
  const auto short_data = put("short.npy", npy_bytes(ok, 20));
  expect_error([&] { read_npy_float(short_data); }, {short_data, "data", "24 bytes", "20 bytes"});
  const auto fortran = put(
      "fortran.npy", npy_bytes("{'descr': '<f4', 'fortran_order': True, 'shape': (2, 3), }", 24));
  expect_error([&] { read_npy_float(fortran); }, {fortran, "fortran_order", "C order", "True"});
  const auto big =
      put("big.npy", npy_bytes("{'descr': '>f4', 'fortran_order': False, 'shape': (2, 3), }", 24));
  expect_error([&] { read_npy_float(big); }, {big, "descr", "'>f4'"});
  const auto ints =
      put("int.npy", npy_bytes("{'descr': '<i8', 'fortran_order': False, 'shape': (2,), }", 16));
  expect_error([&] { read_npy_float(ints); }, {ints, "descr", "'<i8'"});
  const auto noshape =
      put("noshape.npy", npy_bytes("{'descr': '<f4', 'fortran_order': False, }", 0));
  expect_error([&] { read_npy_float(noshape); }, {noshape, "shape"});
  const auto badshape = put(
      "badshape.npy", npy_bytes("{'descr': '<f4', 'fortran_order': False, 'shape': (2, x), }", 8));
  expect_error([&] { read_npy_float(badshape); }, {badshape, "shape", "(2, x)"});
  const auto version =
      put("version.npy", std::string("\x93NUMPY\x07\x00\x10\x00", 10) + std::string(16, ' '));
  expect_error([&] { read_npy_float(version); }, {version, "version", "7.x"});
  const auto floats = put("floats.npy", npy_bytes(ok, 24));
  expect_error([&] { read_npy_uint8(floats); }, {floats, "uint8", "float32"});
}

}  // namespace
}  // namespace craft::signals
