#include <gtest/gtest.h>

#include <fstream>

#include "core/config.h"
#include "core/error.h"
#include "runtime/recovery.h"
#include "test_util.h"

namespace craft::runtime {
namespace {

std::string write_trajectory(const test::TempDir& dir, const std::string& body) {
  const std::string path = dir.file("recovery.json");
  std::ofstream(path) << body;
  return path;
}

const char* kTwoJoints = R"({"format": "craft-recovery-trajectory", "version": 2,
  "control_rate_hz": 50, "joints": ["a", "b"],
  "waypoints": [[0, 0], [1, 1], [2, 2], [3, 3], [4, 4], [5, 5]]})";

TEST(Recovery, ReplayStartsWithoutAJumpAndEndsAtTheSafePose) {
  test::TempDir dir;
  const RecoveryTrajectory t = load_recovery_trajectory(write_trajectory(dir, kTwoJoints));
  RecoveryPlayer player(&t, recovery_action_indices(t, {"a", "b", "c", "d"}, "test"), 4);
  const std::vector<float> current = {10.0f, -10.0f, 7.0f, 8.0f};
  player.start(current.data());
  std::vector<float> a(4);
  player.next(a.data());
  EXPECT_FLOAT_EQ(a[0], 10.0f) << "first command is the current one";
  EXPECT_FLOAT_EQ(a[1], -10.0f);
  EXPECT_FLOAT_EQ(a[2], 7.0f) << "dims outside the trajectory hold";
  int steps = 1;
  while (!player.done()) {
    player.next(a.data());
    ++steps;
  }
  EXPECT_EQ(steps, 6);
  EXPECT_FLOAT_EQ(a[0], 5.0f);
  EXPECT_FLOAT_EQ(a[1], 5.0f);
  EXPECT_FLOAT_EQ(a[3], 8.0f);
  player.next(a.data());
  EXPECT_FLOAT_EQ(a[0], 5.0f) << "after the end it keeps the safe pose";
}

TEST(Recovery, JointsAreMatchedToTheActionEntriesByName) {
  test::TempDir dir;
  const RecoveryTrajectory t = load_recovery_trajectory(write_trajectory(dir, kTwoJoints));
  // A 7-joint arm whose recovery drives its 5th and 2nd entries.
  const std::vector<std::string> actions = {"j1", "b", "j3", "j4", "a", "j6", "gripper"};
  const std::vector<int64_t> indices = recovery_action_indices(t, actions, "test");
  EXPECT_EQ(indices, (std::vector<int64_t>{4, 1}));
  RecoveryPlayer player(&t, indices, 7);
  const std::vector<float> current(7, 0.0f);
  player.start(current.data());
  std::vector<float> a(7);
  while (!player.done()) player.next(a.data());
  EXPECT_EQ(a, (std::vector<float>{0, 5, 0, 0, 5, 0, 0}));
  try {
    recovery_action_indices(t, {"j1", "b", "j3"}, "bundle/recovery.json");
    FAIL() << "a joint the bundle lacks was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bundle/recovery.json: joints: expected names of the "
                                         "bundle's actions (j1, b, j3), found 'a'"),
              std::string::npos)
        << e.what();
  }
}

TEST(Recovery, VersionOneFilesStillLoadAndTheirArmIsNotUsed) {
  test::TempDir dir;
  const RecoveryTrajectory t = load_recovery_trajectory(write_trajectory(
      dir, R"({"format": "craft-recovery-trajectory", "version": 1, "control_rate_hz": 50,
               "arm": "right", "joints": ["b"], "waypoints": [[1], [2]]})"));
  EXPECT_EQ(recovery_action_indices(t, {"a", "b"}, "test"), (std::vector<int64_t>{1}));
}

TEST(Recovery, SavedFilesReadBackAsVersionTwo) {
  test::TempDir dir;
  RecoveryTrajectory t = load_recovery_trajectory(write_trajectory(dir, kTwoJoints));
  t.description = "cut from a test";
  save_recovery_trajectory(dir.file("copy.json"), t);
  const Json written = load_json_file(dir.file("copy.json"));
  EXPECT_EQ(written["version"], 2);
  EXPECT_FALSE(written.contains("arm"));
  const RecoveryTrajectory back = load_recovery_trajectory(dir.file("copy.json"));
  EXPECT_EQ(back.joints, t.joints);
  EXPECT_EQ(back.waypoints, t.waypoints);
  EXPECT_EQ(back.description, "cut from a test");
}

TEST(Recovery, BadFilesAreRefusedNamingTheField) {
  test::TempDir dir;
  auto error_of = [&](const std::string& body) {
    try {
      load_recovery_trajectory(write_trajectory(dir, body));
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error_of(R"({"format": "x"})").find("format: expected \"craft-recovery-trajectory\""),
            std::string::npos);
  std::string ragged = kTwoJoints;
  ragged.replace(ragged.find("[3, 3]"), 6, "[3]");
  EXPECT_NE(error_of(ragged).find("waypoints[3]: expected 2 numbers"), std::string::npos);
  std::string rate = kTwoJoints;
  rate.replace(rate.find("50"), 2, "-1");
  EXPECT_NE(error_of(rate).find("control_rate_hz: expected a positive rate"), std::string::npos);
  std::string twice = kTwoJoints;
  twice.replace(twice.find("\"b\""), 3, "\"a\"");
  EXPECT_NE(error_of(twice).find("joints: expected distinct names"), std::string::npos);
}

}  // namespace
}  // namespace craft::runtime
