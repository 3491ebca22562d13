#pragma once
// Closed-loop rollouts in the MuJoCo simulator through the robot runtime (include/craft/
// runtime.h): the same code path a robot's control process runs. Each 50 Hz step hands the
// runtime what the plant sensed (qpos, qvel, the tactile samples since the last step) and, for
// bundles whose policy is external, the scripted expert's command; the runtime's action drives
// the plant. A simulated operator resets the driver's torque a set time after the arm holds
// at the safe pose, and signals it to the runtime.

#include <cstdint>
#include <string>

#include "core/config.h"
#include "sim/sim_config.h"
#include "sim/unscrew_sim.h"

namespace craft::rollout {

struct ClosedLoopOptions {
  std::string bundle_dir;
  std::string out_dir;
  int64_t rollouts = 10;
  sim::TorqueCondition torque = sim::TorqueCondition::kSufficient;
  uint64_t seed = 0;
  int workers = 1;
  bool recovery = true;        ///< false: failures are reported, the policy keeps driving
  bool timeline = true;        ///< write rollout_<i>_timeline.png
  bool video = false;          ///< write rollout_<i>.mp4: every camera at the control rate
  double reset_delay_s = 1.0;  ///< operator: time at the safe pose before the torque reset
  double max_duration_s = 30.0;
  /// A rollout ends early once the task has stayed successful this long.
  double success_hold_s = 0.5;
  double deadline_ms = 20.0;  ///< the control period at 50 Hz
  /// Pace the control steps at the control rate on the wall clock, as a robot's loop is paced.
  /// The simulator alone runs faster than real time, which leaves work beside the loop (the
  /// policy's chunk prefetch) less time than a robot would.
  bool realtime = false;
  bool progress = true;
  /// true: refuse bundles with a learned policy (the caller asked for the scripted expert).
  bool require_external_policy = false;
  void validate() const;
};

/// Runs the rollouts, writes DIR/summary.json and the timelines, and returns the summary:
/// {"success_rate", "rollouts": [{"success", "recoveries", "duration_s", "false_alarms", ...}],
///  "latency_ms": {"p50", "p99", "max"}, "deadline_misses", ...}.
Json run_closed_loop_rollouts(const sim::SimConfig& config, const ClosedLoopOptions& options);

}  // namespace craft::rollout
