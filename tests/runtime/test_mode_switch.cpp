#include <gtest/gtest.h>

#include <set>
#include <string>

#include "datasets/episode.h"
#include "runtime/mode_switch.h"

namespace craft::runtime {
namespace {

constexpr int kNone = 0, kSuccess = 1, kFailure = 2;

TEST(ModeSwitch, FailureTriggersRecoveryThenAwaitsTheResetThenResumes) {
  ModeSwitch s;
  EXPECT_EQ(s.update(kNone, false, false).mode, Mode::kPolicy);
  EXPECT_EQ(s.update(kSuccess, false, false).mode, Mode::kPolicy);
  const ModeTransition enter = s.update(kFailure, false, false);
  EXPECT_EQ(enter.mode, Mode::kRecovery);
  EXPECT_TRUE(enter.entered_recovery);
  // Still failing, and a stray reset signal during the replay: nothing changes.
  const ModeTransition during = s.update(kFailure, false, true);
  EXPECT_EQ(during.mode, Mode::kRecovery);
  EXPECT_FALSE(during.entered_recovery);
  EXPECT_EQ(s.update(kNone, true, false).mode, Mode::kAwaitReset);
  EXPECT_EQ(s.update(kNone, true, false).mode, Mode::kAwaitReset);
  const ModeTransition resume = s.update(kNone, true, true);
  EXPECT_EQ(resume.mode, Mode::kPolicy);
  EXPECT_TRUE(resume.resumed);
  EXPECT_EQ(s.recoveries(), 1);
  EXPECT_TRUE(s.update(kFailure, false, false).entered_recovery);
  EXPECT_EQ(s.recoveries(), 2);
}

TEST(ModeSwitch, DisabledRecoveryKeepsThePolicy) {
  ModeSwitchConfig config;
  config.recovery_enabled = false;
  ModeSwitch s(config);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(s.update(kFailure, false, false).mode, Mode::kPolicy);
  EXPECT_EQ(s.recoveries(), 0);
}

TEST(ModeSwitch, GraceStepsDelayRetrigger) {
  ModeSwitchConfig config;
  config.resume_grace_steps = 3;
  ModeSwitch s(config);
  s.update(kFailure, false, false);
  s.update(kFailure, true, false);
  EXPECT_TRUE(s.update(kFailure, true, true).resumed);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(s.update(kFailure, false, false).mode, Mode::kPolicy);
  EXPECT_EQ(s.update(kFailure, false, false).mode, Mode::kRecovery);
}

TEST(ModeSwitch, ResetReturnsToPolicy) {
  ModeSwitch s;
  s.update(kFailure, false, false);
  s.reset();
  EXPECT_EQ(s.mode(), Mode::kPolicy);
  EXPECT_EQ(s.recoveries(), 0);
}

TEST(ModeSwitchConfig, ParsesAndRejects) {
  const Json j = Json::parse(R"({"recovery_enabled": false, "resume_grace_steps": 5})");
  const ModeSwitchConfig c = parse_fields<ModeSwitchConfig>(JsonFields(j, "runtime"));
  EXPECT_FALSE(c.recovery_enabled);
  EXPECT_EQ(c.resume_grace_steps, 5);
  EXPECT_THROW(
      parse_fields<ModeSwitchConfig>(JsonFields(Json::parse(R"({"grace": 1})"), "runtime")), Error);
  EXPECT_THROW(parse_fields<ModeSwitchConfig>(
                   JsonFields(Json::parse(R"({"resume_grace_steps": -1})"), "runtime")),
               Error);
}

}  // namespace
// Every flag bit has one name (what the Python package and logs print); other bits have none.
TEST(StepFlags, EveryBitHasOneName) {
  std::set<std::string> names;
  uint32_t named = 0;
  for (uint32_t bit = 1; bit != 0; bit <<= 1) {
    if (const char* name = step_flag_name(bit)) {
      EXPECT_TRUE(names.insert(name).second) << name;
      named |= bit;
    }
  }
  EXPECT_EQ(names.size(), 14u);
  EXPECT_EQ(named, (kUnsafePlan << 1) - 1);  // bits 0..13, kHeld to kUnsafePlan
  EXPECT_STREQ(step_flag_name(kSafetyLimited), "safety_limited");
  EXPECT_STREQ(step_flag_name(kNonFiniteInput), "non_finite_input");
  EXPECT_EQ(step_flag_name(kHeld | kDeadlineMiss), nullptr);
}

}  // namespace craft::runtime
