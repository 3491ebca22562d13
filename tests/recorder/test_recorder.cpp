// The recorder (include/craft/recorder.h): streams at their own rates from their own threads,
// the frame each step takes, clocks, the report, the episode replay against write_episode, and
// an unfinished file's recovery.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <thread>

#include "craft/recorder.h"
#include "datasets/episode.h"
#include "recorder/record_episode.h"
#include "recorder/stream_clock.h"
#include "test_util.h"

namespace craft {
namespace {

namespace rec = craft::recorder;
using test::TempDir;

rec::Robot two_joint_robot(bool camera) {
  rec::Robot robot;
  robot.joint_names = {"shoulder", "gripper"};
  if (camera) robot.cameras = {{"wrist", 4, 6}};
  return robot;
}

rec::Skin one_by_two_skin(double rate_hz) {
  rec::Skin skin;
  skin.sensors = 1;
  skin.taxels = 2;
  skin.rate_hz = rate_hz;
  skin.names = {"pad"};
  skin.layout_mm = {-1.0f, 0.0f, 1.0f, 0.0f};
  return skin;
}

std::vector<uint8_t> frame_of(int64_t index) {
  return std::vector<uint8_t>(4 * 6 * 3, static_cast<uint8_t>(index % 251));
}

TEST(Recorder, RecordsThreeStreamsFromTheirOwnThreadsAtTheirOwnRates) {
  TempDir dir("recorder");
  const std::string path = dir.file("episode.hdf5");
  std::unique_ptr<rec::Recorder> recorder;
  ASSERT_TRUE(
      rec::Recorder::open(path, two_joint_robot(true), one_by_two_skin(400.0), {}, &recorder).ok());
  const int64_t steps = 100;  // 2 s at 50 Hz; the skin at 400 Hz, the camera at 30 fps
  std::thread skin([&] {
    for (int64_t i = 0; i < 800; ++i) {
      const double t = i / 400.0;
      const float v[2] = {static_cast<float>(i), static_cast<float>(-i)};
      ASSERT_TRUE(recorder->append_tactile(&t, v, 1).ok());
    }
  });
  std::thread camera([&] {
    for (int64_t i = 0; i < 60; ++i) {
      ASSERT_TRUE(recorder->append_frame(0, i / 30.0, frame_of(i).data()).ok());
    }
  });
  for (int64_t k = 0; k < steps; ++k) {
    const float q[2] = {0.01f * k, 0.5f};
    const float dq[2] = {0.5f, 0.0f};
    const float a[2] = {0.01f * (k + 1), 0.5f};
    ASSERT_TRUE(recorder->append_step(k / 50.0, q, dq, a).ok());
  }
  skin.join();
  camera.join();
  rec::Closing closing;
  closing.outcome = rec::Outcome::kFailure;
  closing.labels.assign(steps, 2);
  closing.attributes = {{"operator", "ana"}};
  rec::RecordingReport report;
  const rec::Status status = recorder->close(closing, &report);
  ASSERT_TRUE(status.ok()) << status.message;

  const Episode ep = datasets::read_episode(path);
  EXPECT_EQ(ep.num_steps(), steps);
  EXPECT_EQ(ep.num_tactile_samples(), 800);
  EXPECT_EQ(ep.outcome, "failure");
  EXPECT_EQ(ep.joint_names, (std::vector<std::string>{"shoulder", "gripper"}));
  EXPECT_EQ(ep.tactile_names, std::vector<std::string>{"pad"});
  EXPECT_DOUBLE_EQ(ep.tactile_rate_hz, 400.0);
  EXPECT_FLOAT_EQ(ep.tactile.data[2 * 799 + 1], -799.0f);
  EXPECT_FLOAT_EQ(ep.action.data[2 * 99], 1.0f);
  EXPECT_EQ(ep.labels, closing.labels);
  // Each step holds the newest frame taken at or before its time: frame floor(k * 30 / 50).
  for (int64_t k = 0; k < steps; ++k) {
    EXPECT_EQ(ep.images.at("wrist").row(k)[0], static_cast<uint8_t>((k * 30) / 50)) << k;
  }
  EXPECT_EQ(report.steps, steps);
  EXPECT_EQ(report.frames_repeated, 40);  // 100 steps took 60 frames
  EXPECT_EQ(report.frames_skipped, 0);
  EXPECT_TRUE(report.warnings.empty()) << report.warnings[0];
  ASSERT_EQ(report.streams.size(), 3u);
  EXPECT_EQ(report.streams[0].name, "tactile");
  EXPECT_EQ(report.streams[0].samples, 800);
}

TEST(Recorder, RefusesATimeThatGoesBackAndKeepsTheRest) {
  TempDir dir("recorder");
  std::unique_ptr<rec::Recorder> recorder;
  ASSERT_TRUE(
      rec::Recorder::open(dir.file("e.hdf5"), two_joint_robot(false), {}, {}, &recorder).ok());
  const float q[2] = {0.0f, 0.0f};
  for (int k = 0; k < 10; ++k) ASSERT_TRUE(recorder->append_step(k * 0.02, q, q, q).ok());
  const rec::Status back = recorder->append_step(0.1, q, q, q);
  EXPECT_EQ(back.code, rec::StatusCode::kInvalidArgument);
  EXPECT_NE(
      back.message.find("control: time 0.1 s is not after the stream's last sample at 0.18 s"),
      std::string::npos)
      << back.message;
  const float nan[2] = {NAN, 0.0f};
  EXPECT_EQ(recorder->append_step(0.3, nan, q, q).code, rec::StatusCode::kInvalidArgument);
  rec::RecordingReport report;
  ASSERT_TRUE(recorder->close({}, &report).ok());
  EXPECT_EQ(datasets::read_episode(dir.file("e.hdf5")).num_steps(), 10);
  EXPECT_EQ(report.streams[0].refused, 1);
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_NE(report.warnings[0].find("control: 1 samples refused"), std::string::npos);
  EXPECT_EQ(recorder->append_step(0.5, q, q, q).code, rec::StatusCode::kClosed);
}

TEST(Recorder, ReportsAStreamThatStoppedAndAClockThatJumped) {
  TempDir dir("recorder");
  std::unique_ptr<rec::Recorder> recorder;
  ASSERT_TRUE(rec::Recorder::open(dir.file("e.hdf5"), two_joint_robot(false),
                                  one_by_two_skin(100.0), {}, &recorder)
                  .ok());
  const float q[2] = {0.0f, 0.0f};
  for (int k = 0; k < 150; ++k) {
    const double t = k * 0.02;
    if (t < 1.0) {  // the skin stops at 1 s; the steps go on to 3 s, with one 0.8 s gap
      const double ts[2] = {t, t + 0.01};
      const float v[4] = {1, 2, 3, 4};
      ASSERT_TRUE(recorder->append_tactile(ts, v, 2).ok());
    }
    ASSERT_TRUE(recorder->append_step(t < 2.0 ? t : t + 0.8, q, q, q).ok());
  }
  rec::RecordingReport report;
  ASSERT_TRUE(recorder->close({}, &report).ok());
  ASSERT_EQ(report.warnings.size(), 2u);
  EXPECT_NE(report.warnings[0].find("tactile stopped 2.79 s before the last control step"),
            std::string::npos)
      << report.warnings[0];
  EXPECT_NE(report.warnings[1].find("control: 1 gaps longer than 0.5 s (the longest 0.82 s)"),
            std::string::npos)
      << report.warnings[1];
}

TEST(Recorder, WritesTheRateItsSamplesCameAtWhenTheNominalOneIsWrong) {
  TempDir dir("recorder");
  std::unique_ptr<rec::Recorder> recorder;
  ASSERT_TRUE(rec::Recorder::open(dir.file("e.hdf5"), two_joint_robot(false),
                                  one_by_two_skin(1000.0), {}, &recorder)
                  .ok());
  const float q[2] = {0.0f, 0.0f};
  for (int k = 0; k < 50; ++k) {
    for (int i = 0; i < 5; ++i) {  // 250 Hz, not the nominal 1 kHz
      const double t = k * 0.02 + i * 0.004;
      const float v[2] = {1, 2};
      ASSERT_TRUE(recorder->append_tactile(&t, v, 1).ok());
    }
    ASSERT_TRUE(recorder->append_step(k * 0.02 + 0.019, q, q, q).ok());
  }
  rec::RecordingReport report;
  ASSERT_TRUE(recorder->close({}, &report).ok());
  const Episode ep = datasets::read_episode(dir.file("e.hdf5"));
  EXPECT_NEAR(ep.tactile_rate_hz, 250.0, 2.5);
  ASSERT_FALSE(report.warnings.empty());
  EXPECT_NE(report.warnings[0].find("not the nominal 1000 Hz"), std::string::npos);
}

TEST(Recorder, RefusesAMalformedRobotOrSkinNamingTheField) {
  TempDir dir("recorder");
  std::unique_ptr<rec::Recorder> recorder;
  rec::Skin skin = one_by_two_skin(100.0);
  skin.layout_mm = {1.0f, 2.0f, 3.0f};
  const rec::Status status =
      rec::Recorder::open(dir.file("e.hdf5"), two_joint_robot(false), skin, {}, &recorder);
  EXPECT_EQ(status.code, rec::StatusCode::kInvalidArgument);
  EXPECT_NE(status.message.find("skin.layout_mm: expected [M, 2] or [S, M, 2] values (4 or 4), "
                                "found 3"),
            std::string::npos)
      << status.message;
  EXPECT_EQ(rec::Recorder::open(dir.file("e.hdf5"), {}, {}, {}, &recorder).code,
            rec::StatusCode::kInvalidArgument);
  EXPECT_EQ(
      rec::Recorder::open(dir.path() + "/missing/e.hdf5", two_joint_robot(false), {}, {}, &recorder)
          .code,
      rec::StatusCode::kIoError);
}

TEST(Recorder, ClosesEveryRecordingAsAValidFileOrNone) {
  TempDir dir("recorder");
  const float q[2] = {0.0f, 0.0f};
  std::unique_ptr<rec::Recorder> recorder;
  // No step: nothing an episode could hold, so no file.
  ASSERT_TRUE(
      rec::Recorder::open(dir.file("none.hdf5"), two_joint_robot(false), {}, {}, &recorder).ok());
  EXPECT_EQ(recorder->close({}).code, rec::StatusCode::kInvalidArgument);
  EXPECT_FALSE(std::filesystem::exists(dir.file("none.hdf5")));
  // A skin that sent nothing: the file holds no tactile stream. Labels of 3 are refused.
  ASSERT_TRUE(rec::Recorder::open(dir.file("quiet.hdf5"), two_joint_robot(false),
                                  one_by_two_skin(100.0), {}, &recorder)
                  .ok());
  for (int k = 0; k < 5; ++k) ASSERT_TRUE(recorder->append_step(k * 0.02, q, q, q).ok());
  rec::Closing closing;
  closing.labels = {0, 1, 3, 1, 1};
  rec::RecordingReport report;
  const rec::Status status = recorder->close(closing, &report);
  EXPECT_EQ(status.code, rec::StatusCode::kInvalidArgument);
  EXPECT_NE(status.message.find("labels: expected 0 (no-contact), 1 (success) or 2 (failure), "
                                "found 3 at [2]; the file is closed without labels"),
            std::string::npos)
      << status.message;
  const Episode quiet = datasets::read_episode(dir.file("quiet.hdf5"));
  EXPECT_FALSE(quiet.has_tactile());
  EXPECT_TRUE(quiet.labels.empty());
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_NE(report.warnings[0].find("the skin sent no sample"), std::string::npos);
  // Names a file could not tell apart are refused at open.
  rec::Robot twins = two_joint_robot(false);
  twins.joint_names = {"j", "j"};
  const rec::Status refused = rec::Recorder::open(dir.file("twins.hdf5"), twins, {}, {}, &recorder);
  EXPECT_NE(refused.message.find("robot.joint_names: expected distinct, non-empty names, found "
                                 "\"j\" twice"),
            std::string::npos)
      << refused.message;
}

TEST(StreamClock, TheMedianRateIsTheUpperMedianAsTheFormatChecksIt) {
  recorder::StreamClock clock("tactile", 0.5);
  double t = 0.0;
  for (int i = 0; i < 10; ++i) {  // intervals alternate 1 ms and 19 ms: the upper median 19 ms
    ASSERT_TRUE(clock.accept(t));
    t += i % 2 ? 0.019 : 0.001;
  }
  ASSERT_TRUE(clock.accept(t));
  EXPECT_NEAR(clock.median_rate_hz(), 1.0 / 0.019, 0.01 / 0.019);
  EXPECT_FALSE(clock.accept(t));
  EXPECT_FALSE(clock.accept(NAN));
  EXPECT_EQ(clock.refused(), 2);
}

/// Every object both files have, compared: what read_episode gives of each.
void expect_same_content(const Episode& a, const Episode& b) {
  EXPECT_EQ(a.qpos.shape, b.qpos.shape);
  EXPECT_EQ(a.qpos.data, b.qpos.data);
  EXPECT_EQ(a.qvel.data, b.qvel.data);
  EXPECT_EQ(a.action.data, b.action.data);
  EXPECT_EQ(a.tactile.shape, b.tactile.shape);
  EXPECT_EQ(a.tactile.data, b.tactile.data);
  EXPECT_EQ(a.t, b.t);
  EXPECT_EQ(a.tactile_t, b.tactile_t);
  EXPECT_EQ(a.labels, b.labels);
  EXPECT_EQ(a.images.size(), b.images.size());
  for (const auto& [camera, frames] : a.images) EXPECT_EQ(frames.data, b.images.at(camera).data);
  EXPECT_EQ(a.joint_names, b.joint_names);
  EXPECT_EQ(a.tactile_names, b.tactile_names);
  EXPECT_EQ(a.tactile_layout_mm.shape, b.tactile_layout_mm.shape);
  EXPECT_EQ(a.tactile_layout_mm.data, b.tactile_layout_mm.data);
  EXPECT_EQ(a.craft_format, b.craft_format);
  EXPECT_EQ(a.sim, b.sim);
  EXPECT_EQ(a.tactile_rate_hz, b.tactile_rate_hz);
  EXPECT_EQ(a.control_rate_hz, b.control_rate_hz);
  EXPECT_EQ(a.torque_condition, b.torque_condition);
  EXPECT_EQ(a.task, b.task);
  EXPECT_EQ(a.outcome, b.outcome);
}

TEST(RecordEpisode, RecordsTheSameContentAsWriteEpisode) {
  TempDir dir("recorder");
  Episode ep = test::make_episode(30, 500.0);
  ep.joint_names.clear();
  for (int i = 0; i < 16; ++i) ep.joint_names.push_back("j" + std::to_string(i));
  for (int64_t k = 0; k < ep.num_steps(); ++k) ep.t.push_back(k / 50.0);
  for (int64_t i = 0; i < ep.num_tactile_samples(); ++i) ep.tactile_t.push_back(i / 500.0);
  ep.outcome = "success";
  datasets::write_episode(dir.file("written.hdf5"), ep);
  recorder::record_episode(dir.file("recorded.hdf5"), ep);
  expect_same_content(datasets::read_episode(dir.file("written.hdf5")),
                      datasets::read_episode(dir.file("recorded.hdf5")));
  ep.t.clear();
  EXPECT_THROW(recorder::record_episode(dir.file("no_times.hdf5"), ep), EpisodeError);
}

TEST(RecoverEpisode, AnUnfinishedRecordingIsNamedAndClosedAtItsLastCompleteStep) {
  TempDir dir("recorder");
  const std::string path = dir.file("e.hdf5");
  // A child records 1.5 s with a flush every 0.1 s, then dies as kill -9 would leave it.
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    std::unique_ptr<rec::Recorder> recorder;
    rec::RecorderOptions options;
    options.flush_interval_s = 0.1;
    if (!rec::Recorder::open(path, two_joint_robot(true), one_by_two_skin(100.0), options,
                             &recorder)
             .ok()) {
      _exit(3);
    }
    const float q[2] = {0.1f, 0.2f};
    for (int k = 0; k < 75; ++k) {
      const double t = k * 0.02;
      const double ts[2] = {t, t + 0.01};
      const float v[4] = {1, 2, 3, 4};
      recorder->append_tactile(ts, v, 2);
      recorder->append_frame(0, t, frame_of(k).data());
      recorder->append_step(t, q, q, q);
      std::this_thread::sleep_for(std::chrono::milliseconds(4));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // two flushes
    raise(SIGKILL);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << status;

  const datasets::EpisodeSummary summary = datasets::inspect_episode(path);
  EXPECT_TRUE(summary.unfinished);
  ASSERT_EQ(summary.problems.size(), 1u);
  EXPECT_NE(format_problem(path, summary.problems[0])
                .find("expected a closed recording, found an unfinished one"),
            std::string::npos);
  const datasets::RecoveryReport report = datasets::recover_episode(path);
  // Every step was flushed before the kill; a frame waits for a later one, or the wait limit.
  EXPECT_GE(report.steps_kept, 74);
  EXPECT_EQ(report.steps_found, 75);
  const Episode ep = datasets::read_episode(path);
  EXPECT_EQ(ep.num_steps(), report.steps_kept);
  EXPECT_EQ(ep.tactile_t.back(), ep.t.back());  // samples up to the last kept step
  EXPECT_EQ(ep.images.at("wrist").row(ep.num_steps() - 1)[0], ep.num_steps() - 1);
  EXPECT_FALSE(datasets::inspect_episode(path).unfinished);
  EXPECT_THROW(datasets::recover_episode(path), Error);  // closed now: nothing to recover
}

}  // namespace
}  // namespace craft
