// Whole-episode checks of the simulator with the scripted expert: label sequences, task outcome
// per torque condition, rendered images, deterministic generation, and the tactile property the
// estimator relies on (success and failure differ in spectrum, not in energy).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <functional>
#include <numeric>
#include <optional>
#include <string>
#include <utility>

#include "datasets/episode.h"
#include "sim/generate.h"
#include "sim/scripted_expert.h"
#include "sim/unscrew_sim.h"
#include "test_util.h"

namespace craft::sim {
namespace {

SimConfig fast_config(double episode_s) {
  SimConfig c;
  c.render = false;
  c.episode_s = episode_s;
  return c;
}

/// Runs of equal labels, with runs shorter than `min_run` steps (transients at contact changes)
/// dropped and equal neighbours merged.
std::vector<int> label_runs(const std::vector<uint8_t>& labels, size_t min_run) {
  std::vector<std::pair<int, size_t>> runs;
  for (uint8_t l : labels) {
    if (!runs.empty() && runs.back().first == l) {
      ++runs.back().second;
    } else {
      runs.push_back({l, 1});
    }
  }
  std::vector<int> out;
  for (const auto& [label, length] : runs) {
    if (length < min_run) continue;
    if (out.empty() || out.back() != label) out.push_back(label);
  }
  return out;
}

TEST(SimEpisode, LabelSequenceFollowsTheContactState) {
  UnscrewSim sim(fast_config(7.5));
  Episode ep;
  const ScriptedEpisodeRecord good =
      run_scripted_episode(sim, derive_seed(11, 0), TorqueCondition::kSufficient, &ep);
  // No-contact, then turning; a brief loss of seat (cam-out, re-centring) may split the turning.
  const std::vector<int> runs = label_runs(ep.labels, 3);
  ASSERT_GE(runs.size(), 3u);
  EXPECT_EQ(runs.front(), 0);
  EXPECT_EQ(runs[1], 1);
  EXPECT_EQ(runs.back(), 0);
  for (int r : runs) EXPECT_NE(r, 2);
  EXPECT_GT(good.label_counts[1], 40);  // >= 0.8 s of turning
  EXPECT_EQ(good.label_counts[2], 0);
  EXPECT_TRUE(good.screw_out);
  EXPECT_TRUE(validate_episode(ep).empty());
  EXPECT_EQ(ep.num_tactile_samples(), static_cast<int64_t>(7.5 * 1000) - 20 + 1);

  const ScriptedEpisodeRecord bad =
      run_scripted_episode(sim, derive_seed(11, 1), TorqueCondition::kInsufficient, &ep);
  EXPECT_EQ(label_runs(ep.labels, 3), (std::vector<int>{0, 2, 0}));
  EXPECT_EQ(bad.label_counts[1], 0);
  // The clutch slips for the drawn span (1.8-3 s) before the expert lifts.
  EXPECT_GE(bad.clutch_slip_s, 1.7);
  EXPECT_LE(bad.clutch_slip_s, 3.2);
  EXPECT_FALSE(bad.screw_out);
}

// Failure means the clutch slips below the breakaway torque (docs/simulator.md, "Labels"): the
// windup to breakaway, cam-outs and stick-slip of a sufficient setting never count as failure,
// and an insufficient setting never shows success.
TEST(SimEpisode, FailureLabelsOnlyWhereTheTorqueIsInsufficient) {
  UnscrewSim sim(fast_config(7.5));
  Episode ep;
  for (uint64_t i = 0; i < 4; ++i) {
    const ScriptedEpisodeRecord good =
        run_scripted_episode(sim, derive_seed(23, 2 * i), TorqueCondition::kSufficient, &ep);
    EXPECT_EQ(good.label_counts[2], 0) << "sufficient episode " << i;
    EXPECT_EQ(good.skating_s, 0.0) << "sufficient episode " << i;  // so nothing skipped either
    EXPECT_GT(good.label_counts[1], 40) << "sufficient episode " << i;
    const ScriptedEpisodeRecord bad =
        run_scripted_episode(sim, derive_seed(23, 2 * i + 1), TorqueCondition::kInsufficient, &ep);
    EXPECT_EQ(bad.label_counts[1], 0) << "insufficient episode " << i;
    EXPECT_GE(bad.label_counts[2], 50) << "insufficient episode " << i;  // >= 1 s of slipping
  }
}

// The expert's seat loss (sim.seat_loss) presses the bit below the recess under sufficient
// torque: the bit skates, the skate is failure, and the bit re-seats and drives the screw out.
TEST(SimEpisode, ASeatLossSkatesAsAFailureThenReSeatsAndSucceeds) {
  SimConfig c = fast_config(15.0);
  c.seat_loss.probability = 1.0;
  UnscrewSim sim(c);
  Episode ep;
  const ScriptedEpisodeRecord rec =
      run_scripted_episode(sim, derive_seed(0, 0), TorqueCondition::kSufficient, &ep);
  EXPECT_GT(rec.skating_s, 0.5);
  EXPECT_TRUE(rec.success);
  EXPECT_GE(rec.label_counts[2], 10);
  const std::vector<int> runs = label_runs(ep.labels, 3);
  const auto failure = std::find(runs.begin(), runs.end(), 2);
  ASSERT_NE(failure, runs.end());
  EXPECT_NE(std::find(runs.begin(), failure, 1), failure) << "no drive before the skate";
  EXPECT_NE(std::find(failure, runs.end(), 1), runs.end()) << "no drive after the skate";

  // The same episode without the seat loss never skates, and is the seat-loss episode up to the
  // press (the seat loss draws from its own generator); the drive starts at about 2.6 s.
  UnscrewSim clean_sim(fast_config(15.0));
  Episode clean;
  const ScriptedEpisodeRecord plain =
      run_scripted_episode(clean_sim, derive_seed(0, 0), TorqueCondition::kSufficient, &clean);
  EXPECT_EQ(plain.skating_s, 0.0);
  EXPECT_EQ(plain.label_counts[2], 0);
  EXPECT_EQ(std::vector<float>(clean.action.row(0), clean.action.row(120)),
            std::vector<float>(ep.action.row(0), ep.action.row(120)));
  EXPECT_NE(std::vector<float>(clean.action.row(0), clean.action.row(300)),
            std::vector<float>(ep.action.row(0), ep.action.row(300)));
}

// A skate that lasts 0.2 s is a failure from its first step: the simulator asks for the young
// steps to be relabelled (SimTruth::relabel_failure_steps) and run_scripted_episode does so.
TEST(SimEpisode, ALongSkateIsAFailureFromItsFirstStep) {
  SimConfig c = fast_config(6.0);
  c.seat_loss.probability = 1.0;
  UnscrewSim sim(c);
  Episode ep;
  run_scripted_episode(sim, derive_seed(0, 0), TorqueCondition::kSufficient, &ep);
  // The same episode stepped by hand: where the skates are, and the labels as they come.
  sim.reset(derive_seed(0, 0), TorqueCondition::kSufficient);
  ScriptedExpert expert(sim, derive_seed(derive_seed(0, 0), 7));
  std::vector<bool> skating(ep.labels.size(), false);
  int64_t relabelled = 0;
  int64_t pressed_steps = 0;  // the executed action is not the recorded command
  for (size_t k = 1; k < ep.labels.size(); ++k) {
    const Action command = expert.act(sim);
    pressed_steps += command != expert.executed() ? 1 : 0;
    sim.step(expert.executed());
    skating[k] = sim.truth().clutch == ClutchState::kSkating;
    if (sim.truth().relabel_failure_steps > 0) {
      relabelled = sim.truth().relabel_failure_steps;
      // The young steps were labelled no-contact as they came, and are failure in the record.
      for (int64_t i = 1; i <= relabelled; ++i) {
        EXPECT_TRUE(skating[k - static_cast<size_t>(i)]) << "step " << k - static_cast<size_t>(i);
        EXPECT_EQ(ep.labels[k - static_cast<size_t>(i)], 2)
            << "step " << k - static_cast<size_t>(i);
      }
      EXPECT_FALSE(skating[k - static_cast<size_t>(relabelled) - 1]);
    }
  }
  EXPECT_GE(relabelled, 9);  // 0.2 s at 50 Hz, less the step it turned in
  EXPECT_LE(relabelled, 10);
  // Only the press makes them differ (the perturbations are off): 0.6-1.6 s of it.
  EXPECT_GE(pressed_steps, 30);
  EXPECT_LE(pressed_steps, 80);
}

TEST(SimEpisode, SufficientDemosSucceedInsufficientOnesFail) {
  UnscrewSim sim(fast_config(15.0));
  for (uint64_t i = 0; i < 2; ++i) {
    const ScriptedEpisodeRecord ok =
        run_scripted_episode(sim, derive_seed(3, 2 * i), TorqueCondition::kSufficient, nullptr);
    EXPECT_TRUE(ok.success) << "seed index " << 2 * i;
    const ScriptedEpisodeRecord fail = run_scripted_episode(
        sim, derive_seed(3, 2 * i + 1), TorqueCondition::kInsufficient, nullptr);
    EXPECT_FALSE(fail.screw_out);
    EXPECT_FALSE(fail.success);
  }
}

// The recess walls touch the bit only: the right fingers still close on the head and carry the
// screw to the tray, and under insufficient torque the clutch still slips with the bit held.
TEST(SimEpisode, DemosWorkWithTheRecess) {
  SimConfig c = fast_config(15.0);
  c.screw_recess = true;
  UnscrewSim sim(c);
  const ScriptedEpisodeRecord ok =
      run_scripted_episode(sim, derive_seed(3, 0), TorqueCondition::kSufficient, nullptr);
  EXPECT_TRUE(ok.success);
  const ScriptedEpisodeRecord fail =
      run_scripted_episode(sim, derive_seed(3, 1), TorqueCondition::kInsufficient, nullptr);
  EXPECT_FALSE(fail.screw_out);
  EXPECT_GT(sim.truth().clutch_slip_s, 1.0);
}

/// Mean absolute difference of the left arm's joints in `field` over steps [from, to).
double left_arm_gap(const NdArray<float>& a, const NdArray<float>& b, int64_t from, int64_t to) {
  double sum = 0.0;
  for (int64_t k = from; k < to; ++k) {
    for (int j = 0; j < kArmJoints; ++j) sum += std::abs(a.row(k)[j] - b.row(k)[j]);
  }
  return sum / static_cast<double>((to - from) * kArmJoints);
}

/// One sufficient-torque demonstration of the same seed under the default demo settings and
/// under `changed` (applied to a copy), both checked to succeed: {default, changed}.
std::pair<Episode, Episode> demo_pair(const std::function<void(DemonstrationConfig&)>& changed,
                                      SimConfig base_config = fast_config(15.0)) {
  SimConfig changed_config = base_config;
  changed(changed_config.demonstrations);
  UnscrewSim base_sim(base_config);
  UnscrewSim changed_sim(changed_config);
  std::pair<Episode, Episode> episodes;
  const uint64_t seed = derive_seed(5, 0);
  EXPECT_TRUE(
      run_scripted_episode(base_sim, seed, TorqueCondition::kSufficient, &episodes.first).success);
  EXPECT_TRUE(
      run_scripted_episode(changed_sim, seed, TorqueCondition::kSufficient, &episodes.second)
          .success);
  EXPECT_TRUE(validate_episode(episodes.second).empty());
  return episodes;
}

/// The first step at which the left arm's rows of a and b differ by `tolerance` or more.
int64_t first_left_arm_difference(const NdArray<float>& a, const NdArray<float>& b,
                                  double tolerance) {
  int64_t k = 0;
  while (k < a.shape[0] && left_arm_gap(a, b, k, k + 1) < tolerance) ++k;
  return k;
}

/// first_left_arm_difference(a, b, tolerance), checked to come at step `earliest` or later and
/// with `room` steps of both a and b after it; -1 when it does not.
int64_t checked_split(const NdArray<float>& a, const NdArray<float>& b, double tolerance,
                      int64_t earliest, int64_t room) {
  const int64_t split = first_left_arm_difference(a, b, tolerance);
  const int64_t steps = std::min(a.shape[0], b.shape[0]);
  EXPECT_GE(split, earliest) << "the first differing step";
  EXPECT_LT(split + room, steps) << "the first differing step, with " << room << " after it";
  return split >= earliest && split + room < steps ? split : -1;
}

// DART-style demonstrations: the plant follows a perturbed command while the recording keeps the
// expert's correction, and the final descent runs clean so that the demonstration still succeeds.
TEST(SimEpisode, PerturbedDemosRecordTheCorrectionAndStillSucceed) {
  const auto [clean, noisy] =
      demo_pair([](DemonstrationConfig& demo) { demo.perturbation_mm = 2.0; });
  // During the approach (0.2-1.4 s) both record the same command, while the perturbed arm
  // strays by about 2 mm at half a metre's reach (4 mrad).
  EXPECT_LT(left_arm_gap(noisy.action, clean.action, 10, 70), 1e-4);
  EXPECT_GT(left_arm_gap(noisy.qpos, clean.qpos, 10, 70), 1e-3);
}

// demonstrations.drive_perturbation_mm: the same noise during the drive, and the screw still comes
// out.
TEST(SimEpisode, DrivePerturbationMovesTheSeatedBitAndStillSucceeds) {
  const auto [clean, noisy] =
      demo_pair([](DemonstrationConfig& demo) { demo.drive_perturbation_mm = 0.5; });
  // Identical through the approach, the align and the engage (at least 2.5 s), then apart.
  const int64_t split = checked_split(noisy.qpos, clean.qpos, 1e-7, 125, 50);
  ASSERT_GE(split, 0);
  EXPECT_GT(left_arm_gap(noisy.qpos, clean.qpos, split, split + 50), 1e-4);
}

// demonstrations.release_dwell_s: the bit stays on the loose screw that much longer before the
// lift.
TEST(SimEpisode, ReleaseDwellDelaysTheLift) {
  const auto [short_ep, long_ep] =
      demo_pair([](DemonstrationConfig& demo) { demo.release_dwell_s = 0.5; });
  // Identical until the default dwell ends and the short one lifts.
  const int64_t split = checked_split(short_ep.action, long_ep.action, 1e-6, 51, 18);
  ASSERT_GE(split, 0);
  // Over the next 0.36 s the long dwell holds its command while the short one is lifting.
  const auto drift = [&](const NdArray<float>& a) {
    double most = 0.0;
    for (int64_t k = split; k < split + 18; ++k) {
      double sum = 0.0;
      for (int j = 0; j < kArmJoints; ++j) sum += std::abs(a.row(k)[j] - a.row(split - 1)[j]);
      most = std::max(most, sum / kArmJoints);
    }
    return most;
  };
  // (The held bit still follows the loose screw a little: 0.009 against 0.043 rad measured.)
  EXPECT_GT(drift(short_ep.action), 2e-2);
  EXPECT_LT(drift(long_ep.action), drift(short_ep.action) / 3.0);
}

// demonstrations.grasp_settle_s: the right fingers close that much later, with the arm held still
// over the head in between, and the screw still reaches the tray.
TEST(SimEpisode, GraspSettleDelaysTheClose) {
  // On the flat head and the soft grip, the plant the right arm's tracking below was measured
  // on (on the default plant it differs by 1.1e-4 rad as the fingers start to close).
  SimConfig soft = fast_config(15.0);
  soft.screw_recess = false;
  soft.firm_grip = false;
  const auto [quick, settled] =
      demo_pair([](DemonstrationConfig& demo) { demo.grasp_settle_s = 0.3; }, soft);
  // The first step at which the right fingers are commanded to close.
  const auto close_step = [](const NdArray<float>& a) {
    int64_t k = 0;
    while (k < a.shape[0] && a.row(k)[kRightGripperIndex] > 0.029f) ++k;
    return k;
  };
  const int64_t quick_close = close_step(quick.action);
  ASSERT_LT(quick_close + 15, quick.action.shape[0]);
  EXPECT_EQ(close_step(settled.action) - quick_close, 15);  // 0.3 s at 50 Hz
  // The same commands for both arms up to the quick close; over the hold the right arm's
  // joint targets stay put.
  const auto largest_change = [](const NdArray<float>& a, const NdArray<float>& b, int64_t from,
                                 int64_t to, int first_column) {
    double most = 0.0;
    for (int64_t k = from; k < to; ++k) {
      for (int j = first_column; j < first_column + kArmJoints; ++j) {
        most = std::max(most, static_cast<double>(std::abs(a.row(k)[j] - b.row(k)[j])));
      }
    }
    return most;
  };
  EXPECT_LT(largest_change(quick.action, settled.action, 0, quick_close, 0), 1e-6);
  // (The quick fingers start to move a step or two before they pass 29 mm, and the right arm's
  // tracking of the head follows them by 3e-5 rad.)
  constexpr int kRightArmFirst = kArmJoints + 1;  // after the left arm and its gripper
  EXPECT_LT(largest_change(quick.action, settled.action, 0, quick_close, kRightArmFirst), 1e-4);
  const float* before_hold = settled.action.row(quick_close - 1);
  double hold_drift = 0.0;
  for (int64_t k = quick_close; k < quick_close + 15; ++k) {
    for (int j = kRightArmFirst; j < kRightArmFirst + kArmJoints; ++j) {
      hold_drift = std::max(hold_drift, std::abs(static_cast<double>(settled.action.row(k)[j]) -
                                                 static_cast<double>(before_hold[j])));
    }
  }
  EXPECT_LT(hold_drift, 5e-3);
}

/// A sufficient-torque demonstration on the recess plant, followed through the right arm's
/// transport: where the point between the fingers stood from the head's axis along the closing
/// axis (x) as the fingers began to close (mm), how far the screw's head top sank relative to
/// that point over the transport (mm), and whether the screw ended in the tray.
struct CarryOutcome {
  double close_off_axis_mm = 0.0;
  double sag_mm = 0.0;
  bool in_tray = false;
};

CarryOutcome carry(bool firm_grip, double grasp_offset_mm, uint64_t seed) {
  SimConfig c = fast_config(15.0);
  c.screw_recess = true;
  c.firm_grip = firm_grip;
  c.demonstrations.grasp_offset_mm = grasp_offset_mm;
  UnscrewSim sim(c);
  sim.reset(seed, TorqueCondition::kSufficient);
  ScriptedExpert expert(sim, derive_seed(seed, 7));
  std::optional<double> close_off_axis_m;
  std::optional<double> first_gap_m;
  double last_gap_m = 0.0;
  for (int64_t k = 0; k + 1 < c.episode_steps(TorqueCondition::kSufficient); ++k) {
    expert.act(sim);
    if (expert.right_phase() == "close" && !close_off_axis_m) {
      close_off_axis_m = sim.tcp_pose(Arm::kRight).pos[0] - sim.screw_head_pose().pos[0];
    }
    sim.step(expert.executed());
    if (expert.right_phase() != "transport") continue;
    last_gap_m = sim.screw_head_pose().pos[2] - sim.tcp_pose(Arm::kRight).pos[2];
    if (!first_gap_m) first_gap_m = last_gap_m;
  }
  EXPECT_TRUE(close_off_axis_m.has_value()) << "the right fingers never closed";
  EXPECT_TRUE(first_gap_m.has_value()) << "the right arm never transported";
  return {1e3 * close_off_axis_m.value_or(0.0), 1e3 * (first_gap_m.value_or(0.0) - last_gap_m),
          sim.task_success()};
}

// sim.firm_grip: with MuJoCo's default impedance the squeezed 10 g screw creeps down through the
// pads during the carry (measured 2.7-3.0 mm over the 1.4 s transport, against 0.7 mm with the
// firm grip), and a close 6 mm off the axis (demonstrations.grasp_offset_mm) lets it slip out below
// them. With the firm grip the same closes carry it to the tray.
TEST(SimEpisode, FirmGripHoldsTheScrewThroughTheCarry) {
  for (uint64_t i = 0; i < 2; ++i) {
    const uint64_t seed = derive_seed(100, i);
    SCOPED_TRACE("seed index " + std::to_string(i));
    const CarryOutcome soft = carry(false, 0.0, seed);
    const CarryOutcome firm = carry(true, 0.0, seed);
    EXPECT_TRUE(soft.in_tray);
    EXPECT_TRUE(firm.in_tray);
    EXPECT_GT(soft.sag_mm, 2.0);
    EXPECT_GT(firm.sag_mm, 0.0);
    EXPECT_LT(firm.sag_mm, 1.2);
    EXPECT_NEAR(firm.close_off_axis_mm, 0.0, 0.5);
    EXPECT_FALSE(carry(false, 6.0, seed).in_tray);
    const CarryOutcome right_of_axis = carry(true, 6.0, seed);
    EXPECT_NEAR(right_of_axis.close_off_axis_mm, 6.0, 0.5);
    EXPECT_TRUE(right_of_axis.in_tray);
    const CarryOutcome left_of_axis = carry(true, -6.0, seed);
    EXPECT_NEAR(left_of_axis.close_off_axis_mm, -6.0, 0.5);
    EXPECT_TRUE(left_of_axis.in_tray);
  }
}

// Retrying demonstrations: slip, lift to the safe pose, the operator's torque reset, and a
// second attempt that takes the screw out, all in one recording.
TEST(SimEpisode, InsufficientDemosRetryAfterTheTorqueReset) {
  SimConfig config = fast_config(15.0);
  config.demonstrations.retry = true;
  UnscrewSim sim(config);
  Episode ep;
  const ScriptedEpisodeRecord rec =
      run_scripted_episode(sim, derive_seed(3, 1), TorqueCondition::kInsufficient, &ep);
  EXPECT_EQ(static_cast<int64_t>(ep.t.size()),
            config.episode_steps(TorqueCondition::kInsufficient));
  EXPECT_EQ(static_cast<int64_t>(ep.t.size()),
            std::lround(config.demonstrations.retry_episode_s * 50.0));
  ASSERT_GT(rec.torque_reset_s, 0.0);
  EXPECT_EQ(ep.torque_condition, "insufficient");
  const auto reset_step = static_cast<size_t>(std::lround(rec.torque_reset_s * 50.0));
  const std::vector<uint8_t> before(ep.labels.begin(), ep.labels.begin() + reset_step);
  const std::vector<uint8_t> after(ep.labels.begin() + reset_step, ep.labels.end());
  EXPECT_EQ(label_runs(before, 3), (std::vector<int>{0, 2, 0}));
  EXPECT_EQ(std::count(after.begin(), after.end(), 2), 0);
  EXPECT_GT(std::count(after.begin(), after.end(), 1), 40);
  EXPECT_TRUE(rec.success);
  EXPECT_TRUE(validate_episode(ep).empty());
  // Sufficient demonstrations keep their length and never retry.
  const ScriptedEpisodeRecord good =
      run_scripted_episode(sim, derive_seed(3, 0), TorqueCondition::kSufficient, &ep);
  EXPECT_EQ(static_cast<int64_t>(ep.t.size()), config.episode_steps());
  EXPECT_LT(good.torque_reset_s, 0.0);
}

TEST(SimEpisode, ImagesAreNotBlank) {
  SimConfig c;
  c.episode_s = 1.0;
  UnscrewSim sim(c);
  const Observation& obs = sim.reset(2, TorqueCondition::kSufficient);
  ASSERT_EQ(obs.images.size(), 3u);
  std::vector<double> means;
  for (const auto& [name, image] : obs.images) {
    ASSERT_EQ(image.shape, (std::vector<int64_t>{120, 160, 3})) << name;
    const double n = static_cast<double>(image.data.size());
    const double mean = std::accumulate(image.data.begin(), image.data.end(), 0.0) / n;
    double var = 0.0;
    for (uint8_t v : image.data) var += (v - mean) * (v - mean);
    EXPECT_GT(std::sqrt(var / n), 15.0) << name << " is nearly uniform";
    EXPECT_GT(mean, 20.0) << name;
    EXPECT_LT(mean, 235.0) << name;
    means.push_back(mean);
  }
  EXPECT_NE(obs.images.at("global").data, obs.images.at("left_wrist").data);
  EXPECT_NE(obs.images.at("left_wrist").data, obs.images.at("right_wrist").data);
  // A moving arm changes its wrist view.
  const auto before = obs.images.at("left_wrist").data;
  Action a = sim.home_action();
  a[0] += 0.3f;
  for (int k = 0; k < 15; ++k) sim.step(a);
  EXPECT_NE(sim.observation().images.at("left_wrist").data, before);
}

TEST(SimEpisode, GenerationIsDeterministicAcrossWorkerCounts) {
  test::TempDir dir;
  const std::string common = " --episodes 2 --seed 9 --set episode_s=1.2";
  const auto one = test::run_craft("-q generate --out " + dir.file("a") + " --workers 1" + common);
  ASSERT_EQ(one.exit_code, 0) << one.err;
  const auto two = test::run_craft("-q generate --out " + dir.file("b") + " --workers 2" + common);
  ASSERT_EQ(two.exit_code, 0) << two.err;
  for (const char* name : {"episode_000000.hdf5", "episode_000001.hdf5"}) {
    const Episode a = datasets::read_episode(dir.file("a") + "/" + name);
    const Episode b = datasets::read_episode(dir.file("b") + "/" + name);
    EXPECT_EQ(a.qpos.data, b.qpos.data) << name;
    EXPECT_EQ(a.action.data, b.action.data) << name;
    EXPECT_EQ(a.tactile.data, b.tactile.data) << name;
    EXPECT_EQ(a.labels, b.labels) << name;
    ASSERT_EQ(a.images.size(), 3u);
    for (const auto& [cam, img] : a.images) EXPECT_EQ(img.data, b.images.at(cam).data) << cam;
  }
  const Episode first = datasets::read_episode(dir.file("a") + "/episode_000000.hdf5");
  const Episode second = datasets::read_episode(dir.file("a") + "/episode_000001.hdf5");
  EXPECT_EQ(first.torque_condition, "sufficient");
  EXPECT_EQ(second.torque_condition, "insufficient");
  EXPECT_NE(first.tactile.data, second.tactile.data);
  const Json meta = load_json_file(dir.file("a") + "/dataset.json");
  EXPECT_EQ(meta["counts"]["sufficient"], 1);
  EXPECT_EQ(meta["counts"]["insufficient"], 1);
  EXPECT_EQ(meta["seed"], 9);
  EXPECT_EQ(meta["versions"]["mujoco"], mujoco_version());
  EXPECT_EQ(meta["config"]["episode_s"], 1.2);
}

// ---- Tactile: energy does not separate success from failure, spectra do. ----

struct Windows {
  std::vector<std::vector<double>> rms;       // [windows][10]
  std::vector<std::vector<double>> spectrum;  // [windows][bands]
  std::vector<int> label;                     // 1 success, 2 failure
  std::vector<int> episode;
};

constexpr int kWindow = 200;  // 0.2 s at 1 kHz
const std::vector<std::pair<double, double>> kBands = {
    {5, 25}, {25, 45}, {45, 70}, {70, 95}, {95, 120}, {120, 150}, {150, 200}, {200, 300}};

void add_windows(const Episode& ep, int episode_index, Windows& out) {
  const auto ends = tactile_step_ends(ep);
  std::vector<int> sample_label(static_cast<size_t>(ep.num_tactile_samples()), 0);
  int64_t begin = 0;
  for (size_t t = 0; t < ends.size(); ++t) {
    for (int64_t i = begin; i < ends[t]; ++i) sample_label[i] = ep.labels[t];
    begin = ends[t];
  }
  const int channels = 10;
  for (int64_t start = 0; start + kWindow <= ep.num_tactile_samples(); start += kWindow) {
    const int l = sample_label[start];
    if (l == 0) continue;
    bool pure = true;
    for (int64_t i = start; i < start + kWindow; ++i) pure &= sample_label[i] == l;
    if (!pure) continue;
    std::vector<double> rms(channels), bands(kBands.size(), 0.0);
    for (int ch = 0; ch < channels; ++ch) {
      std::vector<double> x(kWindow);
      for (int i = 0; i < kWindow; ++i) x[i] = ep.tactile.data[(start + i) * channels + ch];
      const double mean = std::accumulate(x.begin(), x.end(), 0.0) / kWindow;
      double ss = 0.0;
      for (double& v : x) {
        v -= mean;
        ss += v * v;
      }
      rms[ch] = std::sqrt(ss / kWindow);
      // Hann-windowed periodogram, summed into bands.
      for (int k = 1; k < kWindow / 2; ++k) {
        std::complex<double> acc = 0.0;
        for (int i = 0; i < kWindow; ++i) {
          const double w = 0.5 - 0.5 * std::cos(2 * M_PI * i / (kWindow - 1));
          acc += w * x[i] * std::polar(1.0, -2 * M_PI * k * i / kWindow);
        }
        const double f = k * 1000.0 / kWindow;
        for (size_t b = 0; b < kBands.size(); ++b) {
          if (f >= kBands[b].first && f < kBands[b].second) bands[b] += std::norm(acc);
        }
      }
    }
    const double total = std::accumulate(bands.begin(), bands.end(), 0.0);
    for (double& b : bands) b = std::log(b / total + 1e-9);  // spectral shape, energy removed
    for (double& r : rms) r = std::log(r);
    out.rms.push_back(rms);
    out.spectrum.push_back(bands);
    out.label.push_back(l);
    out.episode.push_back(episode_index);
  }
}

/// Logistic regression trained on even episodes, tested on odd ones, with classes balanced by
/// subsampling; returns the test accuracy.
double logistic_accuracy(const std::vector<std::vector<double>>& x, const std::vector<int>& label,
                         const std::vector<int>& episode) {
  std::vector<size_t> train[2], test[2];
  for (size_t i = 0; i < x.size(); ++i) {
    (episode[i] % 2 == 0 ? train : test)[label[i] == 1 ? 0 : 1].push_back(i);
  }
  const auto balance = [](std::vector<size_t>* sets) {
    const size_t n = std::min(sets[0].size(), sets[1].size());
    std::vector<size_t> out(sets[0].begin(), sets[0].begin() + n);
    out.insert(out.end(), sets[1].begin(), sets[1].begin() + n);
    return out;
  };
  const std::vector<size_t> tr = balance(train), te = balance(test);
  EXPECT_GE(tr.size(), 40u);
  EXPECT_GE(te.size(), 40u);
  const size_t d = x[0].size();
  std::vector<double> mean(d, 0.0), sd(d, 0.0);
  for (size_t i : tr)
    for (size_t j = 0; j < d; ++j) mean[j] += x[i][j] / tr.size();
  for (size_t i : tr)
    for (size_t j = 0; j < d; ++j) sd[j] += std::pow(x[i][j] - mean[j], 2) / tr.size();
  for (double& s : sd) s = std::sqrt(s) + 1e-9;
  std::vector<double> w(d, 0.0);
  double bias = 0.0;
  for (int it = 0; it < 3000; ++it) {
    std::vector<double> grad(d, 0.0);
    double gb = 0.0;
    for (size_t i : tr) {
      double z = bias;
      for (size_t j = 0; j < d; ++j) z += w[j] * (x[i][j] - mean[j]) / sd[j];
      const double err = 1.0 / (1.0 + std::exp(-z)) - (label[i] == 2 ? 1.0 : 0.0);
      for (size_t j = 0; j < d; ++j) grad[j] += err * (x[i][j] - mean[j]) / sd[j] / tr.size();
      gb += err / tr.size();
    }
    for (size_t j = 0; j < d; ++j) w[j] -= 0.5 * (grad[j] + 1e-3 * w[j]);
    bias -= 0.5 * gb;
  }
  int correct = 0;
  for (size_t i : te) {
    double z = bias;
    for (size_t j = 0; j < d; ++j) z += w[j] * (x[i][j] - mean[j]) / sd[j];
    correct += ((z > 0) == (label[i] == 2)) ? 1 : 0;
  }
  return static_cast<double>(correct) / te.size();
}

TEST(SimTactile, SpectraDifferWhileRmsDoesNotSeparate) {
  UnscrewSim sim(fast_config(7.5));
  Windows windows;
  for (int i = 0; i < 24; ++i) {
    Episode ep;
    const auto condition =
        i % 2 == 0 ? TorqueCondition::kSufficient : TorqueCondition::kInsufficient;
    run_scripted_episode(sim, derive_seed(2024, i), condition, &ep);
    add_windows(ep, i / 2, windows);
  }
  const double rms_acc = logistic_accuracy(windows.rms, windows.label, windows.episode);
  const double spec_acc = logistic_accuracy(windows.spectrum, windows.label, windows.episode);
  std::printf("windows %zu: RMS logistic accuracy %.3f, spectral-shape accuracy %.3f\n",
              windows.label.size(), rms_acc, spec_acc);
  EXPECT_LE(rms_acc, 0.75);
  EXPECT_GE(spec_acc, 0.8);
}

}  // namespace
}  // namespace craft::sim
