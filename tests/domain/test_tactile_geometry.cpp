// The tactile geometry as data (domain/episode.h): counts from the samples' shape, layouts
// shared or per sensor, names, magnitudes of field vectors, and the checks of each.

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "domain/episode.h"
#include "test_util.h"

namespace craft {
namespace {

/// A valid 20-step episode whose skin is sensors x taxels (x 3 axes when `vectors`).
Episode skin_episode(int64_t sensors, int64_t taxels, bool vectors) {
  Episode ep = test::make_episode(20, 1000.0, false);
  std::vector<int64_t> shape = {ep.tactile.dim(0), sensors, taxels};
  if (vectors) shape.push_back(3);
  ep.tactile = NdArray<float>(shape);
  for (size_t i = 0; i < ep.tactile.data.size(); ++i) {
    ep.tactile.data[i] = 1.0f + static_cast<float>(i % 7);
  }
  if (taxels != 1 && taxels != kMagnetometersPerSensor) {
    ep.tactile_layout_mm = NdArray<float>({taxels, 2});
    for (int64_t m = 0; m < taxels; ++m) {
      ep.tactile_layout_mm.data[static_cast<size_t>(2 * m)] = static_cast<float>(m % 4) * 4.7f;
      ep.tactile_layout_mm.data[static_cast<size_t>(2 * m + 1)] = static_cast<float>(m / 4) * 4.7f;
    }
  }
  return ep;
}

std::string problems_text(const Episode& ep) {
  std::string all;
  for (const EpisodeProblem& p : validate_episode(ep)) all += format_problem("ep.hdf5", p) + "\n";
  return all;
}

TEST(TactileGeometry, CountsComeFromTheShapeAndTheLayoutIsSharedByEverySensor) {
  const Episode ep = skin_episode(2, 16, true);
  ASSERT_EQ(problems_text(ep), "");
  const TactileGeometry g = tactile_geometry(ep);
  EXPECT_EQ(g.sensors, 2);
  EXPECT_EQ(g.taxels, 16);
  EXPECT_EQ(g.axes, 3);
  EXPECT_EQ(g.sample_shape(), (std::vector<int64_t>{2, 16, 3}));
  EXPECT_EQ(g.values_per_sample(), 96);
  EXPECT_EQ(g.names, (std::vector<std::string>{"sensor_0", "sensor_1"}));
  ASSERT_EQ(g.layout_mm.size(), 64u);
  EXPECT_FLOAT_EQ(g.layout_mm[2 * 5], 4.7f);       // sensor 0, taxel 5: x
  EXPECT_FLOAT_EQ(g.layout_mm[32 + 2 * 5], 4.7f);  // sensor 1 shares it
  EXPECT_FLOAT_EQ(g.layout_mm[32 + 2 * 5 + 1], 4.7f);
  EXPECT_EQ(g.text(), "2 sensors (sensor_0, sensor_1) x 16 taxels, 3 axes");
}

TEST(TactileGeometry, ThePaperSkinNeedsNoLayoutAndOneTaxelSitsAtTheOrigin) {
  const Episode paper = test::make_episode(20, 1000.0, false);
  EXPECT_EQ(tactile_geometry(paper), paper_tactile_geometry());
  EXPECT_FLOAT_EQ(paper_tactile_geometry().layout_mm[2], -5.0f);  // the plus's -x taxel
  Episode single = skin_episode(1, 1, false);
  single.tactile_names = {"vibration"};
  ASSERT_EQ(problems_text(single), "");
  const TactileGeometry g = tactile_geometry(single);
  EXPECT_EQ(g.layout_mm, (std::vector<float>{0.0f, 0.0f}));
  EXPECT_EQ(g.sample_shape(), (std::vector<int64_t>{1, 1}));
  EXPECT_EQ(g.text(), "1 sensor (vibration) x 1 taxel, 1 axis");
}

TEST(TactileGeometry, PerSensorLayoutsAndNamesAreKept) {
  Episode ep = skin_episode(2, 5, false);
  ep.tactile_layout_mm = NdArray<float>({2, 5, 2});
  for (size_t i = 0; i < 20; ++i) ep.tactile_layout_mm.data[i] = static_cast<float>(i);
  ep.tactile_names = {"thumb", "index"};
  ASSERT_EQ(problems_text(ep), "");
  const TactileGeometry g = tactile_geometry(ep);
  EXPECT_EQ(g.layout_mm, ep.tactile_layout_mm.data);
  EXPECT_EQ(g.names, ep.tactile_names);
  EXPECT_NE(g, paper_tactile_geometry());
  EXPECT_TRUE(g.same_counts(paper_tactile_geometry()));
}

TEST(TactileGeometry, MagnitudesOfFieldVectors) {
  Episode ep = skin_episode(1, 5, true);
  for (size_t i = 0; i < ep.tactile.data.size(); i += 3) {
    ep.tactile.data[i] = 3.0f;
    ep.tactile.data[i + 1] = 4.0f;
    ep.tactile.data[i + 2] = static_cast<float>(i % 13);
  }
  const NdArray<float> m = tactile_magnitudes(ep);
  EXPECT_EQ(m.shape, (std::vector<int64_t>{ep.tactile.dim(0), 1, 5}));
  EXPECT_FLOAT_EQ(m.data[0], 5.0f);
  EXPECT_FLOAT_EQ(m.data[4], std::sqrt(25.0f + 144.0f));  // i = 12
  const Episode scalar = skin_episode(2, 5, false);
  EXPECT_EQ(tactile_magnitudes(scalar).data, scalar.tactile.data);
}

TEST(TactileGeometry, ShapeProblemsPrintTheWholeShapeFound) {
  Episode ep = skin_episode(1, 5, true);
  ep.tactile = NdArray<float>({10, 1, 5, 2});
  EXPECT_NE(problems_text(ep).find("ep.hdf5: /observations/tactile: expected float32 [N, S, M] "
                                   "(N >= 1 samples of S sensors x M taxels) or [N, S, M, 3] "
                                   "field vectors, found [10, 1, 5, 2]"),
            std::string::npos)
      << problems_text(ep);
  ep.tactile = NdArray<float>({10, 2});
  EXPECT_NE(problems_text(ep).find("found [10, 2]"), std::string::npos) << problems_text(ep);
}

TEST(TactileGeometry, LayoutAndNamesMustFitTheSkin) {
  Episode ep = skin_episode(2, 16, false);
  ep.tactile_layout_mm = NdArray<float>({5, 2});
  EXPECT_NE(problems_text(ep).find("/observations/tactile_layout_mm: expected float32 [16, 2] or "
                                   "[2, 16, 2] taxel positions (x, y, mm) for the tactile data "
                                   "[400, 2, 16], found [5, 2]"),
            std::string::npos)
      << problems_text(ep);
  ep.tactile_layout_mm = {};
  EXPECT_NE(problems_text(ep).find("required for 16 taxels per sensor"), std::string::npos);
  ep = skin_episode(2, 16, false);
  ep.tactile_names = {"a"};
  EXPECT_NE(problems_text(ep).find("/observations/tactile_names: expected 2 sensor names (one "
                                   "per sensor of /observations/tactile [400, 2, 16]), found 1 "
                                   "names"),
            std::string::npos)
      << problems_text(ep);
  ep.tactile_names = {"a", "a"};
  EXPECT_NE(problems_text(ep).find("distinct, non-empty sensor names, found \"a\", \"a\""),
            std::string::npos)
      << problems_text(ep);
  ep.tactile = {};
  ep.tactile_rate_hz = 0;
  ep.tactile_layout_mm = {};
  EXPECT_NE(problems_text(ep).find("/observations/tactile_names: expected only together with "
                                   "/observations/tactile, found 2 names without tactile data"),
            std::string::npos)
      << problems_text(ep);
}

}  // namespace
}  // namespace craft
