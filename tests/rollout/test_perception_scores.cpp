// The estimator against the plant's truth in closed loop (rollout/perception_scores.h), on a
// hand-made trace whose answers can be counted by eye.

#include <gtest/gtest.h>

#include <cmath>

#include "rollout/perception_scores.h"
#include "rollout/rollout_trace.h"

namespace craft::rollout {
namespace {

constexpr double kDt = 0.02;

/// Steps with these truth labels, confirmed z and raw argmax.
std::vector<StepTrace> trace(const std::vector<int>& labels, const std::vector<int>& z,
                             const std::vector<int>& argmax) {
  std::vector<StepTrace> steps(labels.size());
  for (size_t i = 0; i < labels.size(); ++i) {
    steps[i].t_s = kDt * static_cast<double>(i);
    steps[i].label = static_cast<uint8_t>(labels[i]);
    steps[i].z = static_cast<uint8_t>(z[i]);
    steps[i].probabilities.fill(0.1f);
    steps[i].probabilities[static_cast<size_t>(argmax[i])] = 0.8f;
  }
  return steps;
}

TEST(PerceptionScores, CountsTimesAndOnsetDelays) {
  //                           0  1  2  3  4  5  6  7
  const auto steps = trace({0, 0, 2, 2, 2, 0, 1, 1},   // truth
                           {0, 0, 0, 2, 2, 2, 0, 1},   // confirmed z: late, and late to leave
                           {0, 0, 2, 2, 2, 0, 1, 1});  // raw argmax: right at once
  const PerceptionScores s = score_perception(steps, kDt);
  EXPECT_EQ(s.confirmed[2][0], 1);  // the failure's first step, z still no-contact
  EXPECT_EQ(s.confirmed[2][2], 2);
  EXPECT_EQ(s.confirmed[0][2], 1);  // step 5
  EXPECT_EQ(s.confirmed[1][0], 1);
  EXPECT_DOUBLE_EQ(s.confirmed_accuracy(), 5.0 / 8.0);
  EXPECT_DOUBLE_EQ(s.raw_accuracy(), 1.0);
  EXPECT_NEAR(s.false_failure_s, kDt, 1e-12);
  EXPECT_NEAR(s.missed_failure_s, kDt, 1e-12);
  EXPECT_NEAR(s.scored_s, 8 * kDt, 1e-12);
  // Onsets: failure at 2 (confirmed at 3), no-contact at 5 (never: z says failure through its
  // one step), success at 6 (confirmed at 7). Step 0 is no onset.
  EXPECT_EQ(s.onsets[2], 1);
  ASSERT_EQ(s.onset_delays_s[2].size(), 1u);
  EXPECT_NEAR(s.onset_delays_s[2][0], kDt, 1e-12);
  EXPECT_EQ(s.onsets[0], 1);
  EXPECT_EQ(s.unconfirmed[0], 1);
  EXPECT_TRUE(s.onset_delays_s[0].empty());
  EXPECT_EQ(s.onsets[1], 1);
  EXPECT_NEAR(s.onset_delays_s[1].at(0), kDt, 1e-12);

  const Json j = to_json(s);
  EXPECT_EQ(j["confirmed"]["counts"][2], Json::array({1, 0, 2}));
  EXPECT_DOUBLE_EQ(j["confirmed"]["classes"]["failure"]["recall"].get<double>(), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(j["confirmed"]["classes"]["failure"]["precision"].get<double>(), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(j["false_failure_share"].get<double>(), 1.0 / 8.0);
  EXPECT_EQ(j["onset_to_confirmation"]["no-contact"]["unconfirmed"], 1);
  EXPECT_TRUE(j["onset_to_confirmation"]["no-contact"]["p50_s"].is_null());
}

TEST(PerceptionScores, PoolingAddsCountsAndDelays) {
  const auto steps = trace({0, 2, 2}, {0, 0, 2}, {0, 2, 2});
  PerceptionScores pooled = score_perception(steps, kDt);
  pooled.add(score_perception(steps, kDt));
  EXPECT_EQ(pooled.confirmed[2][0], 2);
  EXPECT_EQ(pooled.onsets[2], 2);
  EXPECT_EQ(pooled.onset_delays_s[2].size(), 2u);
  EXPECT_NEAR(pooled.scored_s, 6 * kDt, 1e-12);
  EXPECT_NEAR(pooled.missed_failure_s, 2 * kDt, 1e-12);
  const PerceptionScores none = score_perception({}, kDt);
  EXPECT_TRUE(std::isnan(none.confirmed_accuracy()));
  EXPECT_TRUE(to_json(none)["confirmed"]["accuracy"].is_null());
}

}  // namespace
}  // namespace craft::rollout
