// The safety limits on one command and its planned chunk (runtime/safety.h), and the limits
// export derives from data or reads from a robot file (export/robot_limits.h).

#include <gtest/gtest.h>

#include <vector>

#include "core/config.h"
#include "core/fs.h"
#include "craft/runtime.h"
#include "datasets/episode.h"
#include "export/robot_limits.h"
#include "runtime/safety.h"
#include "test_util.h"

namespace craft::runtime {
namespace {

/// Two entries: "a" in [-1, 1] moving at most 0.1 a step, "b" in [0, 2] at most 0.5.
SafetyConfig two_joints(SafetyAction on_violation = SafetyAction::kClamp) {
  SafetyConfig c;
  c.on_violation = on_violation;
  c.joints = {{"a", -1.0, 1.0, 0.1}, {"b", 0.0, 2.0, 0.5}};
  return c;
}

TEST(SafetyLimiter, ACommandWithinTheLimitsPassesUntouched) {
  const SafetyLimiter limiter(two_joints(), {"a", "b"}, "test");
  std::vector<float> action = {0.05f, 1.4f};
  const std::vector<float> previous = {0.0f, 1.0f};
  EXPECT_EQ(limiter.apply(action.data(), previous.data(), nullptr, 0, false), 0u);
  EXPECT_EQ(action, (std::vector<float>{0.05f, 1.4f}));
}

TEST(SafetyLimiter, AJumpIsClampedToTheLargestStepAndABoundToTheBound) {
  const SafetyLimiter limiter(two_joints(), {"a", "b"}, "test");
  std::vector<float> action = {0.9f, 5.0f};  // a jumps by 0.9, b leaves its range
  const std::vector<float> previous = {0.0f, 1.8f};
  EXPECT_EQ(limiter.apply(action.data(), previous.data(), nullptr, 0, false), kSafetyLimited);
  EXPECT_FLOAT_EQ(action[0], 0.1f);
  EXPECT_FLOAT_EQ(action[1], 2.0f) << "the bound, within one step of 1.8";
}

TEST(SafetyLimiter, HoldSendsThePreviousCommand) {
  const SafetyLimiter limiter(two_joints(SafetyAction::kHold), {"a", "b"}, "test");
  std::vector<float> action = {0.0f, -0.5f};
  const std::vector<float> previous = {0.0f, 0.2f};
  EXPECT_EQ(limiter.apply(action.data(), previous.data(), nullptr, 0, false), kSafetyLimited);
  EXPECT_EQ(action, previous);
  // The recovery is the safe behaviour: clamped, never held.
  action = {0.0f, -0.5f};
  EXPECT_EQ(limiter.apply(action.data(), previous.data(), nullptr, 0, true), kSafetyLimited);
  EXPECT_FLOAT_EQ(action[1], 0.0f);
}

TEST(SafetyLimiter, AChunkThatWillLeaveTheLimitsIsSeenWhenItIsPlanned) {
  // Each planned step is fine alone; the fourth leaves a's bound, the chunk drifts out.
  const std::vector<float> planned = {0.8f, 1.0f, 0.9f, 1.0f, 1.0f, 1.0f, 1.1f, 1.0f};
  const std::vector<float> previous = {0.6f, 1.0f};
  std::vector<float> action = {0.7f, 1.0f};
  const SafetyLimiter clamp(two_joints(), {"a", "b"}, "test");
  EXPECT_EQ(clamp.apply(action.data(), previous.data(), planned.data(), 4, false), kUnsafePlan);
  EXPECT_FLOAT_EQ(action[0], 0.7f) << "clamp: each action is clamped when its step comes";
  const SafetyLimiter hold(two_joints(SafetyAction::kHold), {"a", "b"}, "test");
  EXPECT_EQ(hold.apply(action.data(), previous.data(), planned.data(), 4, false),
            kUnsafePlan | kSafetyLimited);
  EXPECT_EQ(action, previous) << "hold: the chunk is not started";
  // A step within the chunk too large for the limit is unsafe as well.
  const std::vector<float> jumpy = {0.8f, 1.0f, 0.2f, 1.0f};
  action = {0.7f, 1.0f};
  EXPECT_EQ(clamp.apply(action.data(), previous.data(), jumpy.data(), 2, false), kUnsafePlan);
}

TEST(SafetyLimiter, LimitsMustNameTheBundlesActionsInOrder) {
  test::expect_error(
      [] {
        SafetyLimiter(two_joints(), {"b", "a"}, "bundle/manifest.json");
      },
      {"bundle/manifest.json: safety.joints: expected the bundle's 2 action "
       "entries (b, a), found 2 (a, b)"});
  SafetyConfig bad = two_joints();
  bad.joints[1].max_step = 0.0;
  test::expect_error(
      [&] {
        SafetyLimiter(bad, {"a", "b"}, "bundle/manifest.json");
      },
      {"safety.joints[1].max_step (b): expected a change per control step > 0, "
       "found 0"});
  bad = two_joints();
  bad.joints[0].lower = 2.0;
  test::expect_error(
      [&] {
        SafetyLimiter(bad, {"a", "b"}, "m");
      },
      {"safety.joints[0] (a): expected finite bounds with lower <= upper, found "
       "[2, 1]"});
}

TEST(SafetyLimiter, DisabledChecksNothing) {
  SafetyConfig off = two_joints();
  off.enabled = false;
  const SafetyLimiter limiter(off, {"a", "b"}, "test");
  std::vector<float> action = {50.0f, 50.0f};
  const std::vector<float> previous = {0.0f, 0.0f};
  EXPECT_EQ(limiter.apply(action.data(), previous.data(), nullptr, 0, false), 0u);
  EXPECT_FLOAT_EQ(action[0], 50.0f);
}

/// An episode of 2 joints: "a" (qpos -0.2..0.4), whose commands move by 0.05 a step but jump by
/// 0.3 once, and "b", which holds at 1.
std::string limits_episode(const test::TempDir& dir) {
  Episode ep = test::make_episode(10, 0.0, false);
  ep.qpos = NdArray<float>({10, 2}, 0.0f);
  ep.qvel = NdArray<float>({10, 2}, 0.0f);
  ep.action = NdArray<float>({10, 2}, 0.0f);
  ep.joint_names = {"a", "b"};
  for (int64_t t = 0; t < 10; ++t) {
    ep.qpos.row(t)[0] = -0.2f + 0.6f * static_cast<float>(t) / 9.0f;
    ep.qpos.row(t)[1] = 1.0f;
    ep.action.row(t)[0] = 0.05f * static_cast<float>(t) + (t >= 5 ? 0.3f : 0.0f);
    ep.action.row(t)[1] = 1.0f;
  }
  const std::string path = dir.file("episode.hdf5");
  datasets::write_episode(path, ep);
  return path;
}

TEST(RobotLimits, FromDataTheRangeAndTheLargestStepWidenedByTheMargins) {
  test::TempDir dir;
  const std::string path = limits_episode(dir);
  RobotDescription robot;
  robot.joint_names = robot.action_names = {"a", "b"};
  exporting::SafetySettings
      settings;  // position margin 0.1 x max(range, 1); steps (1 + 1) x the largest
  const std::vector<CommandRange> ranges = datasets::dataset_command_ranges({path});
  const std::vector<JointLimits> limits =
      exporting::limits_from_ranges(ranges, robot, nullptr, settings, "d");
  ASSERT_EQ(limits.size(), 2u);
  // a: commands 0 .. 0.75 and qpos -0.2 .. 0.4: range -0.2 .. 0.75 (0.95, scale 1).
  EXPECT_NEAR(limits[0].lower, -0.3, 1e-6);
  EXPECT_NEAR(limits[0].upper, 0.85, 1e-6);
  EXPECT_NEAR(limits[0].max_step, 2 * 0.35, 1e-6) << "the jump of 0.35 is the largest step";
  // b never moves: its bounds get the margin of 1 unit, its steps the floor.
  EXPECT_NEAR(limits[1].lower, 0.9, 1e-6);
  EXPECT_NEAR(limits[1].upper, 1.1, 1e-6);
  EXPECT_NEAR(limits[1].max_step, 2 * 0.01, 1e-6);
  // The recovery the bundle replays fits the limits too.
  RecoveryTrajectory recovery;
  recovery.joints = {"b"};
  recovery.waypoints = {{1.0f}, {1.5f}};
  const std::vector<JointLimits> with =
      exporting::limits_from_ranges(ranges, robot, &recovery, settings, "d");
  robot.action_names = {"a", "c"};
  test::expect_error(
      [&] { exporting::limits_from_ranges(ranges, robot, nullptr, settings, "data"); },
      {"data: expected what the robot's commands (a, c) did in the data, to derive "
       "safety limits from, found ranges of a, b (give --robot FILE"});
  EXPECT_NEAR(with[1].upper, 1.6, 1e-6);
  EXPECT_NEAR(with[1].max_step, 2 * 0.5, 1e-6);
}

TEST(RobotLimits, ARobotFileGivesEveryEntryInTheBundlesOrder) {
  test::TempDir dir;
  write_file_atomic(dir.file("robot.json"), R"({"kind": "robot", "name": "two",
    "joints": [{"name": "b", "lower": 0, "upper": 2, "max_step": 0.5},
               {"name": "a", "lower": -1, "upper": 1, "max_step": 0.1}]})");
  const exporting::RobotLimitsFile file = exporting::load_robot_limits_file(dir.file("robot.json"));
  RobotDescription robot;
  robot.joint_names = robot.action_names = {"a", "b"};
  const std::vector<JointLimits> limits =
      exporting::limits_from_file(file, dir.file("robot.json"), robot);
  EXPECT_EQ(limits[0].name, "a");
  EXPECT_EQ(limits[1].name, "b");
  robot.action_names = {"a", "b", "c"};
  test::expect_error([&] { exporting::limits_from_file(file, dir.file("robot.json"), robot); },
                     {dir.file("robot.json") + ": joints: expected limits for every action entry "
                                               "of the robot (a, b, c), found none for c"});
  write_file_atomic(dir.file("bad.json"), R"({"kind": "robot", "joints": [{"name": "a",
    "lower": 1, "upper": -1, "max_step": 0.1}]})");
  test::expect_error([&] { exporting::load_robot_limits_file(dir.file("bad.json")); },
                     {"bad.json: joints[0] (a): expected finite bounds"});
}

}  // namespace
}  // namespace craft::runtime
