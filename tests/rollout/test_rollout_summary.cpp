// The rollout module's typed records and their one JSON mapping (summary.json): what a rollout
// did not measure is null, and a picture or a video is listed only when one was written.

#include <gtest/gtest.h>

#include <cmath>

#include "rollout/closed_loop.h"
#include "rollout/rollout_trace.h"

namespace craft::rollout {
namespace {

TEST(RolloutRecord, MapsUnmeasuredValuesToNullAndListsOnlyWrittenFiles) {
  RolloutRecord record;
  record.index = 3;
  record.success = true;
  record.recoveries = 1;
  Json j = to_json(record);
  EXPECT_EQ(j.at("index"), 3);
  EXPECT_TRUE(j.at("success").get<bool>());
  EXPECT_EQ(j.at("recoveries"), 1);
  EXPECT_TRUE(j.at("closest_bit_offset_mm").is_null());  // NaN: never came close
  EXPECT_TRUE(j.at("carry").at("lifted_s").is_null());
  EXPECT_FALSE(j.contains("timeline"));
  EXPECT_FALSE(j.contains("video"));

  record.closest_bit_offset_mm = 1.5;
  record.timeline = "out/rollout_003_timeline.png";
  j = to_json(record);
  EXPECT_EQ(j.at("closest_bit_offset_mm"), 1.5);
  EXPECT_EQ(j.at("timeline"), "out/rollout_003_timeline.png");
}

TEST(ClosedLoopSummary, MapsLatenciesAndEveryRollout) {
  ClosedLoopSummary summary;
  summary.torque = sim::TorqueCondition::kInsufficient;
  summary.success_rate = 0.5;
  summary.step_latency = {1.0, 2.0, 3.0, 40};
  summary.policy_latency = {4.0, 5.0, 6.0, 7};
  summary.rollouts.resize(2);
  summary.rollouts[1].index = 1;
  const Json j = to_json(summary);
  EXPECT_EQ(j.at("torque"), "insufficient");
  EXPECT_EQ(j.at("success_rate"), 0.5);
  EXPECT_EQ(j.at("latency_ms"), (Json{{"p50", 1.0}, {"p99", 2.0}, {"max", 3.0}}));
  EXPECT_EQ(j.at("policy_latency_ms").at("steps"), 7);
  ASSERT_EQ(j.at("rollouts").size(), 2u);
  EXPECT_EQ(j.at("num_rollouts"), 2);
  EXPECT_EQ(j.at("rollouts")[1].at("index"), 1);
  EXPECT_TRUE(j.at("sim_config").is_object());
}

}  // namespace
}  // namespace craft::rollout
