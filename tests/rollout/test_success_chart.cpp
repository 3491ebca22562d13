// `craft chart`: the Fig. 3 bar chart from rollout summaries, and its refusals.

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "core/config.h"
#include "core/error.h"
#include "core/fs.h"
#include "rollout/success_chart.h"
#include "test_util.h"

namespace craft {
namespace {

namespace fs = std::filesystem;

std::string summary(const test::TempDir& dir, const std::string& name, const std::string& torque,
                    double rate, bool recovery) {
  const std::string path = dir.file(name + ".json");
  write_json_atomic(path, Json{{"torque", torque},
                               {"success_rate", rate},
                               {"num_rollouts", 10},
                               {"recovery", recovery}});
  return path;
}

TEST(SuccessChart, BarsFollowTheSummaries) {
  test::TempDir dir;
  const auto bars = rollout::success_bars_from_summaries(
      {"ACT=" + summary(dir, "a", "sufficient", 0.9, false),
       "ACT=" + summary(dir, "b", "insufficient", 0.0, false),
       "CACT(SA+RA)=" + summary(dir, "c", "insufficient", 0.8, true)});
  ASSERT_EQ(bars.size(), 3u);
  EXPECT_EQ(bars[0].group, "ACT");
  EXPECT_EQ(bars[0].series, "sufficient torque, no recovery");
  EXPECT_EQ(bars[2].series, "insufficient torque");
  EXPECT_DOUBLE_EQ(bars[2].fraction, 0.8);
  EXPECT_EQ(bars[2].rollouts, 10);
}

// Seed sets of one policy and condition are one bar over all their rollouts, not bars drawn
// over each other.
TEST(SuccessChart, SeedSetsOfOnePolicyPool) {
  test::TempDir dir;
  const auto bars =
      rollout::success_bars_from_summaries({"CACT=" + summary(dir, "a", "sufficient", 1.0, true),
                                            "CACT=" + summary(dir, "b", "insufficient", 0.9, true),
                                            "CACT=" + summary(dir, "c", "sufficient", 0.9, true),
                                            "CACT=" + summary(dir, "d", "sufficient", 0.8, true),
                                            "ACT=" + summary(dir, "e", "sufficient", 0.0, true)});
  ASSERT_EQ(bars.size(), 3u);
  EXPECT_EQ(bars[0].series, "sufficient torque");
  EXPECT_EQ(bars[0].rollouts, 30);
  EXPECT_NEAR(bars[0].fraction, 0.9, 1e-12);
  EXPECT_EQ(bars[1].series, "insufficient torque");
  EXPECT_EQ(bars[1].rollouts, 10);
  EXPECT_EQ(bars[2].group, "ACT");
}

// A title longer than the bars are wide widens the canvas instead of running off its edge:
// the title's band ends in white columns.
TEST(SuccessChart, LongTitleFitsTheCanvas) {
  test::TempDir dir;
  const auto bars =
      rollout::success_bars_from_summaries({"ACT=" + summary(dir, "a", "sufficient", 0.5, true)});
  const std::string title(90, 'W');
  const std::string png = dir.file("chart.png");
  rollout::render_bar_chart(bars, title, "task success", png);
  const cv::Mat image = cv::imread(png, cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty());
  const cv::Mat title_band_end = image(cv::Rect(image.cols - 10, 0, 10, 45));
  EXPECT_EQ(cv::countNonZero(title_band_end.reshape(1) != 255), 0)
      << "the title reaches the right edge of a " << image.cols << " px canvas";
}

/// A summary with perception counts [truth][estimate] for both estimates.
std::string perception_summary(const test::TempDir& dir, const std::string& name,
                               const std::string& torque, const Json& confirmed, const Json& raw,
                               double false_failure_s) {
  const std::string path = dir.file(name + ".json");
  write_json_atomic(path, Json{{"torque", torque},
                               {"num_rollouts", 5},
                               {"perception",
                                {{"confirmed", {{"counts", confirmed}}},
                                 {"raw", {{"counts", raw}}},
                                 {"scored_s", 2.0},
                                 {"false_failure_s", false_failure_s}}}});
  return path;
}

TEST(PerceptionChart, BarsFollowTheCountsAndPool) {
  test::TempDir dir;
  const Json confirmed = Json::array({{40, 5, 5}, {0, 30, 0}, {5, 0, 15}});  // 85 of 100 right
  const Json raw = Json::array({{50, 0, 0}, {0, 30, 0}, {0, 0, 20}});
  const Json no_failure = Json::array({{50, 0, 0}, {0, 50, 0}, {0, 0, 0}});
  const auto bars = rollout::perception_bars_from_summaries(
      {"CACT=" + perception_summary(dir, "a", "insufficient", confirmed, raw, 0.1),
       "CACT=" + perception_summary(dir, "b", "insufficient", confirmed, raw, 0.3),
       "ACT=" + perception_summary(dir, "c", "sufficient", no_failure, no_failure, 0.0)});
  ASSERT_EQ(bars.size(), 4u + 3u);  // no failure recall where the truth never failed
  // By measure, then by group: every chart lists the measures in one order.
  EXPECT_EQ(bars[0].group, "CACT\ninsufficient torque");
  EXPECT_EQ(bars[0].series, "z accuracy");
  EXPECT_DOUBLE_EQ(bars[0].fraction, 0.85);
  EXPECT_EQ(bars[0].rollouts, 10);
  EXPECT_EQ(bars[1].group, "ACT\nsufficient torque");
  EXPECT_DOUBLE_EQ(bars[1].fraction, 1.0);
  EXPECT_EQ(bars[2].series, "raw argmax accuracy");
  EXPECT_DOUBLE_EQ(bars[2].fraction, 1.0);
  EXPECT_EQ(bars[4].series, "failure recall of z");
  EXPECT_DOUBLE_EQ(bars[4].fraction, 0.75);
  EXPECT_EQ(bars[5].series, "time z says failure, truth not");
  EXPECT_DOUBLE_EQ(bars[5].fraction, 0.4 / 4.0);  // 0.1 + 0.3 s of 2 + 2 s
  EXPECT_EQ(bars[6].group, "ACT\nsufficient torque");
  const std::string png = dir.file("perception.png");
  rollout::render_bar_chart(bars, "perception", "share", png);
  EXPECT_FALSE(cv::imread(png, cv::IMREAD_COLOR).empty());
}

TEST(PerceptionChart, SummariesWithoutScoresAreRefused) {
  test::TempDir dir;
  const std::string old = summary(dir, "old", "sufficient", 1.0, true);
  try {
    rollout::perception_bars_from_summaries({"ACT=" + old});
    FAIL() << "a summary without perception was charted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(old + ": perception"), std::string::npos) << e.what();
  }
  const std::string bad =
      perception_summary(dir, "bad", "sufficient", Json::array({1, 2}), Json::array(), 0.0);
  try {
    rollout::perception_bars_from_summaries({"ACT=" + bad});
    FAIL() << "malformed counts were charted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("perception.confirmed.counts: expected 3 x 3"),
              std::string::npos)
        << e.what();
  }
}

TEST(PerceptionChart, CliDrawsIt) {
  test::TempDir dir;
  const Json counts = Json::array({{8, 1, 1}, {0, 5, 0}, {1, 0, 4}});
  const auto r =
      test::run_craft("chart --perception --summary scripted=" +
                      perception_summary(dir, "a", "insufficient", counts, counts, 0.02) +
                      " --out " + dir.file("p.png"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("z accuracy"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("85.0%"), std::string::npos) << r.out;
  EXPECT_GT(fs::file_size(dir.file("p.png")), 1000u);
}

TEST(SuccessChart, CliWritesThePngAndRefusesBadInput) {
  test::TempDir dir;
  const std::string a = summary(dir, "a", "sufficient", 1.0, true);
  const std::string b = summary(dir, "b", "insufficient", 0.5, true);
  auto r = test::run_craft("chart --summary scripted=" + a + " --summary scripted=" + b +
                           " --out " + dir.file("fig3.png"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("50.0%"), std::string::npos) << r.out;
  EXPECT_GT(fs::file_size(dir.file("fig3.png")), 1000u);

  r = test::run_craft("chart --summary " + a + " --out " + dir.file("x.png"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("LABEL=PATH"), std::string::npos) << r.err;
  write_json_atomic(dir.file("bad.json"), Json{{"torque", "sufficient"}});
  r = test::run_craft("chart --summary x=" + dir.file("bad.json") + " --out " + dir.file("x.png"));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find(dir.file("bad.json") + ": success_rate"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir.file("x.png")));
}

}  // namespace
}  // namespace craft
