#include <gtest/gtest.h>

#include <fstream>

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

const char* kTwoJoints = R"({"format": "craft-recovery-trajectory", "version": 1,
  "control_rate_hz": 50, "arm": "left", "joints": ["a", "b"],
  "waypoints": [[0, 0], [1, 1], [2, 2], [3, 3], [4, 4], [5, 5]]})";

TEST(Recovery, ReplayStartsWithoutAJumpAndEndsAtTheSafePose) {
  test::TempDir dir;
  const RecoveryTrajectory t = load_recovery_trajectory(write_trajectory(dir, kTwoJoints), 4);
  RecoveryPlayer player(&t, 4);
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

TEST(Recovery, RightArmTrajectoriesStartAtHalfTheActionVector) {
  test::TempDir dir;
  std::string body = kTwoJoints;
  body.replace(body.find("\"left\""), 6, "\"right\"");
  EXPECT_EQ(load_recovery_trajectory(write_trajectory(dir, body), 16).first_action_index, 8);
}

TEST(Recovery, BadFilesAreRefusedNamingTheField) {
  test::TempDir dir;
  auto error_of = [&](const std::string& body) {
    try {
      load_recovery_trajectory(write_trajectory(dir, body), 16);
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
}

}  // namespace
}  // namespace craft::runtime
