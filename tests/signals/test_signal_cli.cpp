// `craft signal` and `craft transform`: results and refusals of the built binary.

#include <gtest/gtest.h>

#include <cmath>

#include "core/fs.h"
#include "core/npy.h"
#include "signals/butterworth.h"
#include "signals/cwt.h"
#include "signals/kde.h"
#include "test_util.h"

namespace craft {
namespace {

using test::run_craft;
using test::TempDir;

void expect_failure(const std::string& args, int code, const std::vector<std::string>& fragments) {
  const auto r = run_craft(args);
  EXPECT_EQ(r.exit_code, code) << args << "\n" << r.err;
  for (const auto& f : fragments) {
    EXPECT_NE(r.err.find(f), std::string::npos) << args << ": stderr lacks '" << f << "':\n"
                                                << r.err;
  }
}

class SignalCli : public ::testing::Test {
 protected:
  void SetUp() override {
    NdArray<float> x({2, 600});
    for (int64_t i = 0; i < 1200; ++i) {
      x.data[static_cast<size_t>(i)] =
          static_cast<float>(std::sin(0.3 * i) + 0.2 * std::cos(0.05 * i));
    }
    write_npy(dir_.file("x.npy"), x);
    x_ = x;
  }
  TempDir dir_;
  NdArray<float> x_;
};

TEST_F(SignalCli, CwtWritesMagnitudesAndFrequencies) {
  const auto r =
      run_craft("signal cwt --input " + dir_.file("x.npy") + " --out " + dir_.file("w.npy") +
                " --fs 1000 --fmin 10 --fmax 150 --scales 12 --freqs-out " + dir_.file("f.npy"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto w = read_npy_float(dir_.file("w.npy"));
  EXPECT_EQ(w.shape, (std::vector<int64_t>{2, 12, 600}));
  // Another process may pick other FFTW algorithms: equal to float rounding.
  const auto lib = signals::cwt_magnitude(x_, {1000.0, 10.0, 150.0, 12, 6.0});
  ASSERT_EQ(w.data.size(), lib.data.size());
  float peak = 0;
  for (float v : lib.data) peak = std::max(peak, v);
  for (size_t i = 0; i < w.data.size(); ++i) ASSERT_NEAR(w.data[i], lib.data[i], 1e-5f * peak) << i;
  const auto f = read_npy_double(dir_.file("f.npy"));
  EXPECT_EQ(f.shape, (std::vector<int64_t>{12}));
  EXPECT_DOUBLE_EQ(f.data.front(), 10.0);
  EXPECT_DOUBLE_EQ(f.data.back(), 150.0);
}

TEST_F(SignalCli, BandpassBothModes) {
  for (const std::string mode : {"causal", "zerophase"}) {
    const auto r = run_craft("signal bandpass --input " + dir_.file("x.npy") + " --out " +
                             dir_.file("y.npy") + " --fs 1000 --low 5 --high 150 --mode " + mode);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto y = read_npy_float(dir_.file("y.npy"));
    const auto lib = signals::bandpass(x_, signals::butter_bandpass(4, 5, 150, 1000),
                                       signals::parse_filter_mode(mode));
    EXPECT_EQ(y.shape, x_.shape);
    EXPECT_EQ(y.data, lib.data) << mode;
  }
}

TEST_F(SignalCli, KdeImage) {
  NdArray<float> p({5, 2});
  p.data = {0, 0, 4, 0, -4, 0, 0, 4, 0, -4};
  NdArray<float> v({5});
  v.data = {1, 2, 3, 4, 5};
  write_npy(dir_.file("p.npy"), p);
  write_npy(dir_.file("v.npy"), v);
  const auto r =
      run_craft("signal kde --positions " + dir_.file("p.npy") + " --values " + dir_.file("v.npy") +
                " --grid 8x12 --extent -6,6,-4,4 --sigma 2 --out " + dir_.file("k.npy"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto k = read_npy_float(dir_.file("k.npy"));
  EXPECT_EQ(k.shape, (std::vector<int64_t>{8, 12}));
  EXPECT_EQ(k.data, signals::kde_images(p, v, {8, 12, -6, 6, -4, 4, 2}).data);
}

TEST_F(SignalCli, RefusalsNameTheSettingAndValue) {
  const std::string in = " --input " + dir_.file("x.npy") + " --out " + dir_.file("o.npy");
  expect_failure("signal cwt --out o.npy --fs 1000", 2, {"craft signal", "--input"});
  expect_failure("signal cwt" + in + " --fs 1000 --fmin 150 --fmax 150", 1, {"fmin_hz", "150"});
  expect_failure("signal cwt" + in + " --fs 1000 --fmax 500", 1, {"fmax_hz", "Nyquist", "500"});
  expect_failure("signal cwt" + in + " --fs 0", 1, {"fs_hz", "0"});
  expect_failure("signal cwt" + in + " --fs 1000 --fmin 1", 1, {"window", "600"});
  expect_failure("signal cwt --input " + dir_.file("missing.npy") + " --out o.npy --fs 1000", 1,
                 {"missing.npy", "cannot open"});
  NdArray<float> cube({2, 2, 400});
  write_npy(dir_.file("cube.npy"), cube);
  expect_failure("signal cwt --input " + dir_.file("cube.npy") + " --out o.npy --fs 1000", 1,
                 {"cube.npy", "[N] or [B, N]", "[2, 2, 400]"});
  expect_failure("signal bandpass" + in + " --fs 1000 --low 20 --high 500", 1,
                 {"high_hz", "Nyquist", "500"});
  expect_failure("signal bandpass" + in + " --fs 1000 --low 200 --high 100", 1, {"low_hz", "200"});
  expect_failure("signal bandpass" + in + " --fs -1 --low 5 --high 100", 1, {"fs_hz", "-1"});
  expect_failure("signal bandpass" + in + " --fs 1000 --low 5 --high 100 --mode forward", 1,
                 {"--mode", "forward"});
  expect_failure("signal bandpass" + in + " --fs 1000 --low 5 --high 100 --order 0", 1,
                 {"order", "0"});
  NdArray<float> p({5, 3});
  write_npy(dir_.file("p3.npy"), p);
  NdArray<float> v({5});
  write_npy(dir_.file("v.npy"), v);
  expect_failure("signal kde --positions " + dir_.file("p3.npy") + " --values " +
                     dir_.file("v.npy") + " --out o.npy",
                 1, {"p3.npy", "[M, 2]", "[5, 3]"});
  NdArray<float> p2({4, 2});
  write_npy(dir_.file("p2.npy"), p2);
  expect_failure("signal kde --positions " + dir_.file("p2.npy") + " --values " +
                     dir_.file("v.npy") + " --out o.npy",
                 1, {"v.npy", "[4]", "[5]"});
  const std::string kde = "signal kde --positions " + dir_.file("p2.npy") + " --values " +
                          dir_.file("p2.npy") + " --out o.npy";
  expect_failure(kde + " --grid 32x", 2, {"--grid", "32x"});
  expect_failure(kde + " --extent 1,2,3", 2, {"--extent", "1,2,3"});
  expect_failure(kde + " --sigma 0", 1, {"sigma_mm", "0"});
  expect_failure(kde + " --extent 5,1,0,1", 1, {"xmin_mm", "5"});
  expect_failure("signal", 2, {"craft signal"});
  NdArray<float> gap = x_;
  gap.data[7] = std::nanf("");
  write_npy(dir_.file("gap.npy"), gap);
  for (const char* command : {"cwt --fs 1000", "bandpass --fs 1000 --low 5 --high 100"}) {
    expect_failure(std::string("signal ") + command + " --input " + dir_.file("gap.npy") +
                       " --out " + dir_.file("o.npy"),
                   1, {"gap.npy", "expected finite values", "nan", "flat index 7"});
  }
  EXPECT_FALSE(path_exists(dir_.file("o.npy")));
}

TEST(TransformCli, WritesPicturesAndTheExactTensors) {
  TempDir dir;
  Episode ep = test::make_episode(60, 1000.0, false);
  datasets::write_episode(dir.file("ep.hdf5"), ep);
  const auto r = run_craft("transform --episode " + dir.file("ep.hdf5") + " --out " +
                           dir.file("out") + " --step 55");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* name :
       {"step55_sa.png", "step55_ra.png", "timeline.png", "step55_scalograms.npy",
        "step55_bandpassed.npy", "step55_sa.npy", "ra1_freqs_hz.npy", "timeline_frames.npy"}) {
    EXPECT_TRUE(path_exists(dir.file("out/") + name)) << name;
  }
  const auto scal = read_npy_float(dir.file("out/step55_scalograms.npy"));
  EXPECT_EQ(scal.shape, (std::vector<int64_t>{16, 64, 64}));
  const auto frames = read_npy_float(dir.file("out/timeline_frames.npy"));
  EXPECT_EQ(frames.shape, (std::vector<int64_t>{4, 2, 2, 64, 64}));
  // The newest stacked frame is the episode's frame 3.
  for (int64_t i = 0; i < 64 * 64; ++i) {
    ASSERT_EQ(scal.data[static_cast<size_t>(3 * 64 * 64 + i)],
              frames.data[static_cast<size_t>(3 * 4 * 64 * 64 + i)]);
  }
}

TEST(TransformCli, Refusals) {
  TempDir dir;
  expect_failure("transform --out " + dir.file("o"), 2, {"--episode"});
  expect_failure("transform --episode " + dir.file("none.hdf5") + " --out " + dir.file("o"), 1,
                 {"none.hdf5"});
  Episode ep = test::make_episode(20, 1000.0, false);
  datasets::write_episode(dir.file("ep.hdf5"), ep);
  expect_failure(
      "transform --episode " + dir.file("ep.hdf5") + " --out " + dir.file("o") + " --step 20", 1,
      {"--step", "0..19", "20"});
  expect_failure("transform --episode " + dir.file("ep.hdf5") + " --out " + dir.file("o") +
                     " --set tactile.ra2_high_hz=600",
                 1, {"tactile.ra2_high_hz", "Nyquist", "600"});
  expect_failure("transform --episode " + dir.file("ep.hdf5") + " --out " + dir.file("o") +
                     " --set tactile.num_scale=3",
                 1, {"num_scale"});
  Episode plain = test::make_episode(20, 0.0, false);
  datasets::write_episode(dir.file("plain.hdf5"), plain);
  expect_failure("transform --episode " + dir.file("plain.hdf5") + " --out " + dir.file("o"), 1,
                 {"tactile", "none"});
}

}  // namespace
}  // namespace craft
