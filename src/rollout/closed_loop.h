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
#include "rollout/fault_injection.h"
#include "rollout/rollout_trace.h"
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
  bool recovery = true;  ///< false: failures are reported, the policy keeps driving
  bool timeline = true;  ///< write rollout_<i>_timeline.png
  bool video = false;    ///< write rollout_<i>.mp4: every camera at the control rate
  /// Write rollout_<i>.hdf5, the rollout as an episode (its commands as the actions, its labels
  /// and outcome), through the recorder while it runs.
  bool record = false;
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
  FaultOptions fault;  ///< a sensor fault to inject into what the runtime sees
  /// OptionError naming the bad option; `plant_sensors`: the simulated skin's sensors.
  void validate(int64_t plant_sensors) const;
};

/// Percentiles of per-step times, milliseconds.
struct LatencyStats {
  double p50_ms = 0.0;
  double p99_ms = 0.0;
  double max_ms = 0.0;
  int64_t steps = 0;  ///< how many times were measured
};

/// What a set of closed-loop rollouts gave: summary.json.
struct ClosedLoopSummary {
  std::string policy;  ///< the bundle's policy, or "scripted (external, through the runtime)"
  std::string bundle_dir;
  std::string estimator;
  sim::TorqueCondition torque = sim::TorqueCondition::kSufficient;
  bool recovery = true;  ///< the loop's and the bundle's switch together
  uint64_t seed = 0;
  double success_rate = 0.0;
  int64_t recoveries = 0;
  int64_t false_alarms = 0;
  int64_t deadline_misses = 0;
  int64_t sensor_fault_steps = 0;    ///< steps the runtime flagged a sensor fault at
  int64_t safety_limited_steps = 0;  ///< commands the safety limits clamped or held
  int64_t unsafe_plan_steps = 0;     ///< steps whose planned chunk left the limits
  PerceptionScores perception;       ///< pooled over the rollouts
  LatencyStats step_latency;         ///< the whole runtime step()
  LatencyStats perception_latency;   ///< tactile transform, estimator and filter
  LatencyStats policy_latency;       ///< the learned policy's queries alone
  double deadline_ms = 0.0;
  bool realtime = false;
  double reset_delay_s = 0.0;
  double max_duration_s = 0.0;
  sim::SimConfig sim_config;    ///< the plant as the loop ran it (cameras, rendering)
  FaultOptions fault;           ///< as injected (full_scale_ut resolved from the bundle)
  std::string on_sensor_fault;  ///< the bundle's sensor_health.on_fault
  std::vector<RolloutRecord> rollouts;
};

/// The injected fault over the rollouts that reached its onset: summary.json's "faults".
struct FaultSummary {
  int64_t injected = 0;  ///< rollouts that reached the onset
  int64_t detected = 0;  ///< of which the runtime flagged the fault
  std::optional<double> latency_p50_ms, latency_max_ms;
  int64_t false_recoveries = 0;  ///< recoveries started while the fault was active
  int64_t successes = 0;         ///< of the injected rollouts
};
FaultSummary summarize_faults(const std::vector<RolloutRecord>& rollouts);

/// summary.json's mapping.
Json to_json(const ClosedLoopSummary& summary);

/// Runs the rollouts, writes DIR/summary.json and the timelines, and returns the summary.
ClosedLoopSummary run_closed_loop_rollouts(const sim::SimConfig& config,
                                           const ClosedLoopOptions& options);

}  // namespace craft::rollout
