// Parity with Debian's python3-scipy (1.10): Butterworth band-pass coefficients, sosfilt_zi,
// sosfilt and sosfiltfilt; and numpy reading our .npy files (and us reading numpy's).

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/npy.h"
#include "signals/butterworth.h"
#include "test_util.h"

namespace craft::signals {
namespace {

using test::TempDir;

const std::string kScript = std::string(CRAFT_SOURCE_DIR) + "/tests/reference/signals_scipy.py";

struct Case {
  int order;
  double low, high, fs;
};

class ScipyParity : public ::testing::TestWithParam<Case> {};

TEST_P(ScipyParity, ButterSosfiltSosfiltfilt) {
  CRAFT_REQUIRE_PYTHON("numpy scipy");
  const Case c = GetParam();
  TempDir dir;
  std::mt19937_64 rng(42);
  std::normal_distribution<double> noise;
  NdArray<double> x({600});
  for (int64_t i = 0; i < 600; ++i) {
    x.data[static_cast<size_t>(i)] =
        30.0 + std::sin(2 * M_PI * 40 * i / c.fs) + 0.3 * noise(rng) + (i > 300 ? 2.0 : 0.0);
  }
  write_npy(dir.file("x.npy"), x);
  const auto result = test::run_command(
      std::string(CRAFT_TEST_PYTHON) + " " + kScript + " butter " + std::to_string(c.order) + " " +
      std::to_string(c.low) + " " + std::to_string(c.high) + " " + std::to_string(c.fs) + " " +
      dir.file("x.npy") + " " + dir.path());
  ASSERT_EQ(result.exit_code, 0) << result.err;

  const Sos sos = butter_bandpass(c.order, c.low, c.high, c.fs);
  const auto ref_sos = read_npy_double(dir.file("sos.npy"));
  ASSERT_EQ(ref_sos.shape, (std::vector<int64_t>{static_cast<int64_t>(sos.size()), 6}));
  for (size_t i = 0; i < sos.size(); ++i) {
    for (size_t j = 0; j < 6; ++j) {
      const double ref = ref_sos.data[i * 6 + j];
      EXPECT_NEAR(sos[i][j], ref, 1e-12 * std::max(1.0, std::abs(ref)))
          << "row " << i << " col " << j;
    }
  }
  const auto zi = sosfilt_zi(sos);
  const auto ref_zi = read_npy_double(dir.file("zi.npy"));
  for (size_t i = 0; i < zi.size(); ++i) {
    EXPECT_NEAR(zi[i][0], ref_zi.data[2 * i], 1e-10);
    EXPECT_NEAR(zi[i][1], ref_zi.data[2 * i + 1], 1e-10);
  }
  const auto y = sosfilt(sos, x.data);
  const auto yy = sosfiltfilt(sos, x.data);
  const auto ref_y = read_npy_double(dir.file("sosfilt.npy"));
  const auto ref_yy = read_npy_double(dir.file("sosfiltfilt.npy"));
  for (size_t i = 0; i < y.size(); ++i) {
    EXPECT_NEAR(y[i], ref_y.data[i], 1e-9) << i;
    EXPECT_NEAR(yy[i], ref_yy.data[i], 1e-9) << i;
  }
}

INSTANTIATE_TEST_SUITE_P(Bands, ScipyParity,
                         ::testing::Values(Case{4, 5, 150, 1000}, Case{4, 20, 200, 1000},
                                           Case{4, 5, 150, 500}, Case{3, 5, 150, 1000},
                                           Case{2, 20, 200, 450}, Case{1, 30, 60, 500},
                                           Case{5, 1, 10, 100}));

TEST(NpyPython, NumpyReadsOursAndWeReadNumpys) {
  CRAFT_REQUIRE_PYTHON("numpy");
  TempDir dir;
  NdArray<float> f({3, 4});
  for (size_t i = 0; i < f.data.size(); ++i) f.data[i] = 0.25f * static_cast<float>(i);
  write_npy(dir.file("ours.npy"), f);
  const auto check = test::run_command(
      std::string(CRAFT_TEST_PYTHON) + " -c \"import numpy as np; a = np.load('" +
      dir.file("ours.npy") +
      "'); assert a.dtype == np.float32 and a.shape == (3, 4) and a[2, 3] == 2.75; "
      "np.save('" +
      dir.file("theirs.npy") +
      "', np.arange(6, dtype=np.float64).reshape(2, 3)); "
      "np.save('" +
      dir.file("bytes.npy") +
      "', np.arange(5, dtype=np.uint8)); "
      "np.save('" +
      dir.file("scalar.npy") + "', np.float32(7))\"");
  ASSERT_EQ(check.exit_code, 0) << check.err;
  const auto theirs = read_npy_double(dir.file("theirs.npy"));
  EXPECT_EQ(theirs.shape, (std::vector<int64_t>{2, 3}));
  EXPECT_EQ(theirs.data[5], 5.0);
  EXPECT_EQ(read_npy_uint8(dir.file("bytes.npy")).data, (std::vector<uint8_t>{0, 1, 2, 3, 4}));
  const auto scalar = read_npy_float(dir.file("scalar.npy"));
  EXPECT_TRUE(scalar.shape.empty());
  ASSERT_EQ(scalar.data.size(), 1u);
  EXPECT_EQ(scalar.data[0], 7.0f);
}

}  // namespace
}  // namespace craft::signals
