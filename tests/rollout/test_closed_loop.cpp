// Closed-loop rollouts through the robot runtime in the MuJoCo simulator, with an estimator
// trained here on simulator data: the recovery path end to end, --no-recovery, --realtime, the
// summary's schema, the timeline pictures, the MP4s, and the refusals of bad arguments.

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/config.h"
#include "estimator_fixtures.h"
#include "test_util.h"

namespace craft {
namespace {

namespace fs = std::filesystem;

bool is_png(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[8] = {};
  in.read(magic, 8);
  return in && std::string(magic + 1, 3) == "PNG" && fs::file_size(path) > 1000;
}

// An ISO base-media file: the first box is "ftyp".
bool is_mp4(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char head[8] = {};
  in.read(head, 8);
  return in && std::string(head + 4, 4) == "ftyp" && fs::file_size(path) > 10000;
}

Json rollout(const std::string& bundle, const std::string& torque, const std::string& out,
             const std::string& extra = "", std::string* printed = nullptr) {
  const auto r = test::run_craft("-q rollout --bundle " + bundle + " --torque " + torque +
                                 " --rollouts 2 --workers 2 --seed 5 --out " + out + " " + extra);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  if (printed != nullptr) *printed = r.out;
  return load_json_file(out + "/summary.json");
}

/// One insufficient-torque rollout with recovery: detected, recovered, the torque reset.
void expect_recovered(const Json& r) {
  EXPECT_GE(r["recoveries"].get<int64_t>(), 1);
  EXPECT_EQ(r["torque_resets"].get<int64_t>(), r["recoveries"].get<int64_t>());
  EXPECT_EQ(r["false_alarms"].get<int64_t>(), 0);
  EXPECT_GT(r["duration_s"].get<double>(), 5.0);
  EXPECT_TRUE(is_png(r["timeline"].get<std::string>())) << r["timeline"];
  // The recovery lifts the bit off a screw still in its thread: a seat loss, with its reason.
  ASSERT_GE(r["seat_losses"].size(), 1u) << r.dump(1);
  const Json& loss = r["seat_losses"][0];
  EXPECT_LT(loss["screw_rise_mm"].get<double>(), 1.0);
  EXPECT_FALSE(loss["reasons"].empty()) << loss.dump();
  for (const char* key : {"t_s", "bit_lateral_mm", "bit_along_mm", "bit_tilt_deg"}) {
    EXPECT_TRUE(loss[key].is_number()) << key;
  }
}

/// One sufficient-torque rollout: the screw out, grasped around its head, carried without a
/// drop and let go inside the tray.
void expect_screw_carried_to_the_tray(const Json& r) {
  EXPECT_TRUE(is_mp4(r["video"].get<std::string>())) << r["video"];
  EXPECT_GT(r["seated_s"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(r["max_screw_rise_mm"].get<double>(), 8.0);
  EXPECT_LT(r["closest_bit_offset_mm"].get<double>(), 0.1);
  // The breakaway can push the bit just past the recess's 1.5 mm for a step or two, but the
  // expert never leaves the head before the screw is out.
  for (const auto& loss : r["seat_losses"]) {
    EXPECT_TRUE(loss["head_contact"].get<bool>()) << loss.dump();
    EXPECT_LT(loss["bit_lateral_mm"].get<double>(), 2.5) << loss.dump();
  }
  // One close of the right fingers, around the head (the expert grasps 1 mm below its top),
  // and the screw is carried up and over the tray's wall.
  ASSERT_EQ(r["grasps"].size(), 1u) << r.dump(1);
  const Json& at = r["grasps"][0]["tcp_from_head_mm"];
  EXPECT_LT(std::hypot(at[0].get<double>(), at[1].get<double>()), 2.0) << at;
  EXPECT_NEAR(at[2].get<double>(), -1.0, 1.5) << at;
  EXPECT_LT(r["grasps"][0]["head_tilt_deg"].get<double>(), 5.0) << r["grasps"][0];
  // The expert's bit lifts straight off: the loose screw has not moved sideways by the close,
  // and has risen a little off the bit's press (1.2-2.5 mm measured in 20 rollouts).
  const Json& moved = r["grasps"][0]["head_moved_mm"];
  EXPECT_LT(std::hypot(moved[0].get<double>(), moved[1].get<double>()), 1.5) << moved;
  EXPECT_GT(moved[2].get<double>(), 0.5) << moved;
  EXPECT_LT(moved[2].get<double>(), 5.0) << moved;
  EXPECT_GT(r["loose_screw_lift_mm"].get<double>(), 30.0) << r.dump(1);
  // Carried without a drop, let go over the tray (its walls are 37 mm from the centre), and
  // at rest inside it.
  const Json& carry = r["carry"];
  ASSERT_TRUE(carry["lifted_s"].is_number()) << carry;
  ASSERT_TRUE(carry["opened_s"].is_number()) << carry;
  EXPECT_GT(carry["opened_s"].get<double>(), carry["lifted_s"].get<double>());
  EXPECT_TRUE(carry["dropped_s"].is_null()) << carry;
  EXPECT_NEAR(carry["widest_grip_command_mm"].get<double>(), 2.0, 0.5) << carry;
  // The expert lifts an upright screw and carries it at about 0.37 m/s, 0.8 m/s^2 at most (on
  // the Fig. 3 settings; measured).
  EXPECT_LT(carry["lifted_head_tilt_deg"].get<double>(), 5.0) << carry;
  EXPECT_GT(carry["peak_tcp_speed_mm_s"].get<double>(), 100.0) << carry;
  EXPECT_LT(carry["peak_tcp_speed_mm_s"].get<double>(), 1000.0) << carry;
  EXPECT_GT(carry["peak_tcp_accel_m_s2"].get<double>(), 0.1) << carry;
  EXPECT_LT(carry["peak_tcp_accel_m_s2"].get<double>(), 5.0) << carry;
  const Json& opened = carry["opened_head_from_tray_mm"];
  const Json& end = r["screw_end_from_tray_mm"];
  for (int i = 0; i < 2; ++i) {
    EXPECT_LT(std::abs(opened[i].get<double>()), 37.0) << opened;
    EXPECT_LT(std::abs(end[i].get<double>()), 37.0) << end;
  }
  EXPECT_GT(opened[2].get<double>(), end[2].get<double>()) << opened << end;
}

/// Each fault type, injected as the drive meets the clutch's slip (3 s, when the estimator's
/// failure evidence builds up): detected within 200 ms, and no recovery started while it lasts.
/// A fault that clears lets the loop recover from the real failure and take the screw out.
void expect_faults_caught(const std::string& bundle, const test::TempDir& dir) {
  for (const char* kind : {"frozen", "saturated", "dropout", "clock"}) {
    SCOPED_TRACE(kind);
    const std::string out = dir.file(std::string("fault-") + kind);
    std::string printed;
    const Json s =
        rollout(bundle, "insufficient", out,
                std::string("--no-timeline --max-duration 6 --fault ") + kind + " --fault-at 3.0",
                &printed);
    const Json& f = s["faults"];
    EXPECT_EQ(f["kind"], kind);
    EXPECT_EQ(f["injected"].get<int64_t>(), 2) << f.dump(1);
    EXPECT_EQ(f["detected"].get<int64_t>(), 2) << f.dump(1);
    EXPECT_LT(f["detection_latency_ms"]["max"].get<double>(), 200.0) << f.dump(1);
    EXPECT_EQ(f["false_recoveries"].get<int64_t>(), 0) << f.dump(1);
    EXPECT_EQ(f["on_sensor_fault"], "hold");
    EXPECT_GT(s["sensor_fault_steps"].get<int64_t>(), 0);
    EXPECT_NE(printed.find(std::string("fault ") + kind + " at 3.00 s"), std::string::npos)
        << printed;
  }
  const Json transient = rollout(bundle, "insufficient", dir.file("fault-transient"),
                                 "--no-timeline --fault frozen --fault-at 3.0 --fault-for 0.5");
  EXPECT_EQ(transient["success_rate"].get<double>(), 1.0) << transient.dump(1);
  EXPECT_GE(transient["recoveries"].get<int64_t>(), 2);
  EXPECT_EQ(transient["faults"]["false_recoveries"].get<int64_t>(), 0);
}

/// summary.json's "perception": every step of every rollout scored once, pooled as the sum of the
/// rollouts' own scores; under insufficient torque the failure is a truth onset z confirms.
void expect_perception_scored(const Json& summary, bool failing) {
  const Json& pooled = summary["perception"];
  int64_t pooled_steps = 0;
  for (const auto& row : pooled["confirmed"]["counts"]) {
    for (const auto& n : row) pooled_steps += n.get<int64_t>();
  }
  int64_t rollout_steps = 0;
  for (const auto& r : summary["rollouts"]) {
    for (const auto& row : r["perception"]["raw"]["counts"]) {
      for (const auto& n : row) rollout_steps += n.get<int64_t>();
    }
  }
  EXPECT_EQ(pooled_steps, rollout_steps);
  EXPECT_NEAR(pooled["scored_s"].get<double>(), 0.02 * static_cast<double>(pooled_steps), 1e-9);
  EXPECT_GT(pooled["confirmed"]["accuracy"].get<double>(), 0.5) << pooled.dump(1);
  const Json& failure = pooled["onset_to_confirmation"]["failure"];
  if (failing) {
    EXPECT_GE(failure["onsets"].get<int64_t>(), 1) << pooled.dump(1);
    EXPECT_GT(failure["p50_s"].get<double>(), 0.0) << pooled.dump(1);
  } else {
    EXPECT_EQ(failure["onsets"].get<int64_t>(), 0) << pooled.dump(1);
    EXPECT_TRUE(pooled["missed_failure_s"].get<double>() == 0.0) << pooled.dump(1);
  }
}

/// The scripted policy that loses its seat (sim.seat_loss): the bit skates, and the truth is
/// failure for every step of a skate that lasts 0.2 s, from its first (docs/simulator.md,
/// "Labels"); with recovery off nothing the estimator says changes what the plant does.
void expect_skates_are_failures(const std::string& bundle, const std::string& out) {
  const auto r =
      test::run_craft("-q rollout --bundle " + bundle +
                      " --torque sufficient --rollouts 2 --workers 2 --seed 2 --out " + out +
                      " --no-recovery --no-timeline --set seat_loss.probability=1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json summary = load_json_file(out + "/summary.json");
  for (const auto& rollout : summary["rollouts"]) {
    const double skating_s = rollout["skating_s"].get<double>();
    EXPECT_GT(skating_s, 0.5) << rollout.dump(1);
    int64_t failure_steps = 0;  // the truth's row of the confusion
    for (const auto& n : rollout["perception"]["confirmed"]["counts"][2]) {
      failure_steps += n.get<int64_t>();
    }
    EXPECT_GE(0.02 * static_cast<double>(failure_steps), 0.6 * skating_s) << rollout.dump(1);
    EXPECT_LE(0.02 * static_cast<double>(failure_steps), skating_s + 0.04) << rollout.dump(1);
    EXPECT_TRUE(rollout["success"].get<bool>());
  }
  EXPECT_GE(summary["perception"]["onset_to_confirmation"]["failure"]["onsets"].get<int64_t>(), 2);
}

/// A simulator of another skin than the bundle's is refused before any rollout, and so is a
/// fault on a pad it does not have.
void expect_other_skins_refused(const std::string& bundle, const std::string& out) {
  auto refused =
      test::run_craft("rollout --bundle " + bundle + " --out " + out + " --set tactile.sensors=1");
  EXPECT_EQ(refused.exit_code, 1) << refused.err;
  EXPECT_NE(refused.err.find("io.tactile.geometry: expected the simulator's skin (1 sensor"),
            std::string::npos)
      << refused.err;
  EXPECT_NE(refused.err.find("samples [1, 5]"), std::string::npos) << refused.err;
  EXPECT_NE(refused.err.find("found 2 sensors"), std::string::npos) << refused.err;
  EXPECT_FALSE(fs::exists(out + "/summary.json"));
  // The same counts in another layout: the SA images would come from the wrong places.
  refused =
      test::run_craft("rollout --bundle " + bundle + " --out " + out + " --set tactile.pitch_mm=4");
  EXPECT_EQ(refused.exit_code, 1) << refused.err;
  EXPECT_NE(refused.err.find("found the same counts with another taxel layout"), std::string::npos)
      << refused.err;
  refused = test::run_craft("rollout --bundle " + bundle + " --out " + out +
                            " --set tactile.sensors=1 --fault frozen --fault-sensor 1");
  EXPECT_EQ(refused.exit_code, 2) << refused.err;
  EXPECT_NE(refused.err.find("--fault-sensor: expected a sensor index in [0, 0]"),
            std::string::npos)
      << refused.err;
}

TEST(ClosedLoop, ScriptedPolicyRecoversThroughTheRuntime) {
  test::TempDir dir;
  const auto generated = test::run_craft("-q generate --out " + dir.file("data") +
                                         " --episodes 10 --no-images --seed 3 --workers 2");
  ASSERT_EQ(generated.exit_code, 0) << generated.err;
  const std::string config = test::write_paper_estimator_config(dir.file("estimator.json"));
  const auto trained = test::run_craft("-q --threads 2 train --config " + config + " --data " +
                                       dir.file("data") + " --out " + dir.file("run") +
                                       " --set train.epochs=4 --set data.windows_per_class=150");
  ASSERT_EQ(trained.exit_code, 0) << trained.err;
  const auto exported =
      test::run_craft("export --estimator " + dir.file("run") + " --out " + dir.file("bundle"));
  ASSERT_EQ(exported.exit_code, 0) << exported.err;

  expect_other_skins_refused(dir.file("bundle"), dir.file("other_skin"));

  // Insufficient torque: the runtime detects the slip, replays the recovery, the operator
  // resets the torque and the expert's second attempt takes the screw out.
  // --record writes each rollout as an episode through the recorder, while it runs.
  const Json with = rollout(dir.file("bundle"), "insufficient", dir.file("with"), "--record");
  EXPECT_EQ(with["success_rate"].get<double>(), 1.0) << with.dump(1);
  ASSERT_EQ(with["rollouts"].size(), 2u);
  for (const auto& r : with["rollouts"]) expect_recovered(r);
  const Episode recorded = datasets::read_episode(dir.file("with/rollout_000.hdf5"));
  EXPECT_EQ(recorded.outcome, "success");
  EXPECT_EQ(recorded.torque_condition, "insufficient");
  EXPECT_NEAR(recorded.duration_s(), with["rollouts"][0]["duration_s"].get<double>(), 0.03);
  EXPECT_NE(std::find(recorded.labels.begin(), recorded.labels.end(), 2), recorded.labels.end());
  EXPECT_EQ(static_cast<int64_t>(recorded.tactile_t.size()), recorded.num_tactile_samples());
  expect_perception_scored(with, true);
  for (const char* key : {"p50", "p99", "max"}) {
    EXPECT_GT(with["latency_ms"][key].get<double>(), 0.0) << key;
  }
  EXPECT_LE(with["latency_ms"]["p50"].get<double>(), with["latency_ms"]["p99"].get<double>());
  EXPECT_TRUE(with.contains("deadline_misses"));

  // Without recovery the clutch keeps slipping: the screw stays in.
  const Json without = rollout(dir.file("bundle"), "insufficient", dir.file("without"),
                               "--no-recovery --no-timeline");
  EXPECT_EQ(without["success_rate"].get<double>(), 0.0);
  EXPECT_EQ(without["recoveries"].get<int64_t>(), 0);
  EXPECT_FALSE(fs::exists(dir.file("without/rollout_000_timeline.png")));
  for (const auto& r : without["rollouts"]) {
    // Seated and driving, but the clutch slips: the screw does not climb.
    EXPECT_GT(r["seated_s"].get<double>(), 0.5);
    EXPECT_LT(r["max_screw_rise_mm"].get<double>(), 1.0);
  }

  // A bundle exported without the switch behaves the same, and the report says so.
  const auto exported_off = test::run_craft("export --estimator " + dir.file("run") +
                                            " --no-recovery --out " + dir.file("bundle_off"));
  ASSERT_EQ(exported_off.exit_code, 0) << exported_off.err;
  // Paced at 50 Hz on the wall clock (--realtime): the 400 steps of each rollout take 8 s.
  std::string printed;
  const auto paced_start = std::chrono::steady_clock::now();
  const Json off = rollout(dir.file("bundle_off"), "insufficient", dir.file("off"),
                           "--no-timeline --max-duration 8 --realtime", &printed);
  EXPECT_GE(std::chrono::duration<double>(std::chrono::steady_clock::now() - paced_start).count(),
            8.0);
  EXPECT_TRUE(off["realtime"].get<bool>());
  EXPECT_FALSE(without["realtime"].get<bool>());
  EXPECT_FALSE(off["recovery"].get<bool>());
  EXPECT_EQ(off["recoveries"].get<int64_t>(), 0);
  EXPECT_EQ(off["success_rate"].get<double>(), 0.0);
  EXPECT_NE(printed.find("recovery off"), std::string::npos) << printed;

  // Sufficient torque: success with no false recovery; --video adds an MP4 per rollout.
  const Json sufficient =
      rollout(dir.file("bundle"), "sufficient", dir.file("sufficient"), "--video");
  EXPECT_EQ(sufficient["success_rate"].get<double>(), 1.0) << sufficient.dump(1);
  EXPECT_EQ(sufficient["false_alarms"].get<int64_t>(), 0);
  expect_perception_scored(sufficient, false);
  // A live skin never trips the sensor-health checks.
  for (const Json* s : {&with, &without, &sufficient}) {
    EXPECT_EQ((*s)["sensor_fault_steps"].get<int64_t>(), 0) << s->dump(1);
    EXPECT_FALSE(s->contains("faults"));
  }
  expect_faults_caught(dir.file("bundle"), dir);
  expect_skates_are_failures(dir.file("bundle"), dir.file("skates"));
  for (const auto& r : sufficient["rollouts"]) expect_screw_carried_to_the_tray(r);
  // No screw comes out under insufficient torque without recovery: no grasp, no lift.
  for (const auto& r : without["rollouts"]) {
    EXPECT_TRUE(r["grasps"].empty()) << r.dump(1);
    EXPECT_EQ(r["loose_screw_lift_mm"].get<double>(), 0.0);
    EXPECT_TRUE(r["carry"]["lifted_s"].is_null()) << r["carry"];
    EXPECT_TRUE(r["carry"]["opened_s"].is_null()) << r["carry"];
  }
}

TEST(ClosedLoop, BadArgumentsAreRefused) {
  test::TempDir dir;
  auto r = test::run_craft("rollout --no-recovery --out " + dir.file("x"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--bundle"), std::string::npos) << r.err;
  r = test::run_craft("rollout --realtime --out " + dir.file("x"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--realtime needs --bundle"), std::string::npos) << r.err;
  r = test::run_craft("rollout --record --out " + dir.file("x"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--record needs --bundle"), std::string::npos) << r.err;
  r = test::run_craft("rollout --bundle " + dir.file("missing") + " --out " + dir.file("x"));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find(dir.file("missing")), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir.file("x/summary.json")));
  r = test::run_craft("rollout --video --out " + dir.file("x"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("not implemented yet"), std::string::npos) << r.err;
  r = test::run_craft("rollout --bundle " + dir.file("missing") + " --reset-delay -1 --out " +
                      dir.file("x"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--reset-delay"), std::string::npos) << r.err;
  r = test::run_craft("rollout --fault frozen --out " + dir.file("x"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--fault needs --bundle"), std::string::npos) << r.err;
  r = test::run_craft("rollout --bundle " + dir.file("missing") + " --fault melted --out " +
                      dir.file("x"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--fault"), std::string::npos) << r.err;
  for (const char* bad : {"--fault-at -1", "--fault-sensor 2"}) {
    r = test::run_craft("rollout --bundle " + dir.file("missing") + " --fault frozen " + bad +
                        " --out " + dir.file("x"));
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find(std::string(bad).substr(0, std::string(bad).find(' '))), std::string::npos)
        << r.err;
  }
}

}  // namespace
}  // namespace craft
