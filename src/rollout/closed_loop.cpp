#include "rollout/closed_loop.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <mutex>
#include <optional>
#include <vector>

#include "core/error.h"
#include "core/fs.h"
#include "core/loop_pacer.h"
#include "core/progress.h"
#include "core/stats.h"
#include "craft/runtime.h"
#include "estimator/estimator_config.h"
#include "rollout/rollout_recording.h"
#include "rollout/rollout_timeline.h"
#include "rollout/rollout_trace.h"
#include "rollout/rollout_video.h"
#include "runtime/bundle.h"
#include "runtime/manifest.h"
#include "runtime/recovery.h"
#include "runtime/sensor_health.h"
#include "sim/generate.h"
#include "sim/parallel.h"
#include "sim/recovery.h"
#include "sim/scripted_expert.h"

namespace craft::rollout {

namespace {

using runtime::Mode;

std::string runtime_error(const std::string& what, const runtime::Status& status) {
  return what + ": " + status.message;
}

std::unique_ptr<runtime::Runtime> load_runtime(const ClosedLoopOptions& options) {
  runtime::RuntimeOptions runtime_options;
  runtime_options.threads = 1;
  runtime_options.deadline_ms = options.deadline_ms;
  runtime_options.recovery_enabled = options.recovery;
  std::unique_ptr<runtime::Runtime> rt;
  const runtime::Status status = runtime::Runtime::load(options.bundle_dir, runtime_options, &rt);
  if (status.code == runtime::StatusCode::kNotImplemented) {
    throw NotImplementedError(runtime_error("bundle " + options.bundle_dir, status));
  }
  if (!status.ok()) throw Error(runtime_error(options.bundle_dir, status));
  return rt;
}

struct BundleSettings {
  signals::TactileTransformConfig transform;  ///< the estimator's, for the timeline pictures
  bool recovery_enabled = true;               ///< the bundle's own mode-switch setting
  runtime::SensorHealthConfig sensor_health;  ///< the sensor's range, for injected saturation
  TactileGeometry skin;                       ///< what the estimator was trained on
};

BundleSettings bundle_settings(const std::string& bundle_dir) {
  const runtime::BundleManifest manifest = runtime::read_manifest(bundle_dir);
  const std::string config_path = bundle_dir + "/" + manifest.models.estimator.config;
  BundleSettings settings;
  settings.transform =
      estimator::estimator_config_from_json(load_json_file(config_path), config_path).signals;
  settings.recovery_enabled = manifest.mode_switch.recovery_enabled;
  settings.sensor_health = manifest.sensor_health;
  settings.skin = manifest.io.tactile.geometry;
  return settings;
}

/// "<out_dir>/rollout_<index, 3 digits><suffix>": a rollout's picture or video.
std::string rollout_file(const std::string& out_dir, int64_t index, const char* suffix) {
  char name[64];
  std::snprintf(name, sizeof name, "rollout_%03lld%s", static_cast<long long>(index), suffix);
  return out_dir + "/" + name;
}

/// Updates the trace's seat milestones from the plant's truth after a step.
void track_seat(const sim::UnscrewSim& plant, double dt_s, RolloutTrace& trace) {
  constexpr double kNearHead_m = 0.005;
  constexpr size_t kMaxSeatLosses = 5;
  const sim::SimTruth& truth = plant.truth();
  if (truth.seated) trace.seated_s += dt_s;
  trace.skating_s = truth.skating_s;
  if (trace.seated_last_step && !truth.seated && !truth.screw_released &&
      trace.seat_losses.size() < kMaxSeatLosses) {
    trace.seat_losses.push_back(
        {plant.time_s(), 1000.0 * truth.screw_rise_m, truth.bit, sim::unseated_reasons(truth.bit)});
  }
  trace.seated_last_step = truth.seated;
  trace.max_screw_rise_mm = std::max(trace.max_screw_rise_mm, 1000.0 * plant.truth().screw_rise_m);
  const auto tip = plant.tcp_pose(sim::Arm::kLeft).pos;
  const sim::Pose head = plant.screw_head_pose();
  const std::array<double, 3> axis{head.rot[2], head.rot[5], head.rot[8]};
  std::array<double, 3> rel{};
  for (int i = 0; i < 3; ++i) rel[i] = tip[i] - head.pos[i];
  const double along = rel[0] * axis[0] + rel[1] * axis[1] + rel[2] * axis[2];
  if (along > kNearHead_m) return;
  double lateral2 = 0.0;
  for (int i = 0; i < 3; ++i) lateral2 += std::pow(rel[i] - along * axis[i], 2);
  const double offset_mm = 1000.0 * std::sqrt(lateral2);
  if (!(trace.closest_bit_offset_mm <= offset_mm)) trace.closest_bit_offset_mm = offset_mm;
}

/// The head top minus the tray's centre, world frame, in mm.
std::array<double, 3> head_from_tray_mm(const sim::UnscrewSim& plant) {
  const auto head = plant.screw_head_pose().pos;
  const auto tray = plant.tray_center();
  std::array<double, 3> mm{};
  for (int i = 0; i < 3; ++i) mm[i] = 1000.0 * (head[i] - tray[i]);
  return mm;
}

/// The screw's axis from the vertical, in degrees.
double head_tilt_deg(const sim::UnscrewSim& plant) {
  const double axis_z = std::clamp(plant.screw_head_pose().rot[8], -1.0, 1.0);
  return std::acos(axis_z) * 180.0 / M_PI;
}

/// Updates the carry milestones: the lift, a drop out of the shut fingers, the first opening.
void track_carry(const sim::UnscrewSim& plant, double dt_s, float grip_command_m, bool closed,
                 bool opening, RolloutTrace& trace) {
  constexpr double kLifted_mm = 20.0;
  // Farther than the screw is long (28 mm): the fingers no longer hold it. A screw that turns or
  // slides in the fingers stays nearer.
  constexpr double kDropped_m = 0.030;
  // A screw set down upright in the tray has its head top 28 mm above the tray's centre: the
  // fingers may slide down it there.
  constexpr double kSetDownBelow_mm = 38.0;
  CarryTrace& carry = trace.carry;
  if (!carry.lifted_s) {
    if (trace.loose_screw_lift_mm < kLifted_mm) return;
    carry.lifted_s = plant.time_s();
    carry.lifted_head_tilt_deg = head_tilt_deg(plant);
  }
  if (carry.opened_s) return;
  if (opening) {
    carry.opened_s = plant.time_s();
    carry.opened_head_from_tray_mm = head_from_tray_mm(plant);
    return;
  }
  const std::array<double, 3> from_tray = head_from_tray_mm(plant);
  if (!closed || carry.dropped_s || from_tray[2] <= kSetDownBelow_mm) {
    // A difference across a gap in the span is not a velocity.
    carry.last_tcp_m.reset();
    carry.last_tcp_velocity_m_s.reset();
    return;
  }
  carry.widest_grip_command_mm = std::max(carry.widest_grip_command_mm, 1000.0 * grip_command_m);
  const auto head = plant.screw_head_pose().pos;
  const auto tcp = plant.tcp_pose(sim::Arm::kRight).pos;
  if (carry.last_tcp_m) {
    std::array<double, 3> velocity{};
    double speed2 = 0.0;
    for (int i = 0; i < 3; ++i) {
      velocity[i] = (tcp[i] - (*carry.last_tcp_m)[i]) / dt_s;
      speed2 += velocity[i] * velocity[i];
    }
    carry.peak_tcp_speed_mm_s = std::max(carry.peak_tcp_speed_mm_s, 1000.0 * std::sqrt(speed2));
    if (carry.last_tcp_velocity_m_s) {
      double accel2 = 0.0;
      for (int i = 0; i < 3; ++i) {
        accel2 += std::pow((velocity[i] - (*carry.last_tcp_velocity_m_s)[i]) / dt_s, 2);
      }
      carry.peak_tcp_accel_m_s2 = std::max(carry.peak_tcp_accel_m_s2, std::sqrt(accel2));
    }
    carry.last_tcp_velocity_m_s = velocity;
  }
  carry.last_tcp_m = tcp;
  double gap2 = 0.0;
  for (int i = 0; i < 3; ++i) gap2 += (tcp[i] - head[i]) * (tcp[i] - head[i]);
  if (gap2 > kDropped_m * kDropped_m) {
    carry.dropped_s = plant.time_s();
    carry.dropped_head_from_tray_mm = from_tray;
  }
}

/// Updates the trace's grasp and carry milestones after a step that applied `action`.
void track_grasp(const sim::UnscrewSim& plant, const std::array<float, sim::kActionDim>& action,
                 double dt_s, RolloutTrace& trace) {
  // Half-way between the expert's open (30 mm) and closed (2 mm) finger commands.
  constexpr float kClosedBelow_m = 0.016f;
  constexpr size_t kMaxGrasps = 3;
  const bool closed = action[sim::kRightGripperIndex] < kClosedBelow_m;
  const bool closing = closed && !trace.right_closed_last_step;
  const bool opening = !closed && trace.right_closed_last_step;
  trace.right_closed_last_step = closed;
  if (!plant.truth().screw_released) return;
  const auto head = plant.screw_head_pose().pos;
  if (!trace.released_head_m) trace.released_head_m = head;
  const std::array<double, 3>& released = *trace.released_head_m;
  trace.loose_screw_lift_mm = std::max(trace.loose_screw_lift_mm, 1000.0 * (head[2] - released[2]));
  track_carry(plant, dt_s, action[sim::kRightGripperIndex], closed, opening, trace);
  if (!closing || trace.grasps.size() >= kMaxGrasps) return;
  const auto tcp = plant.tcp_pose(sim::Arm::kRight).pos;
  GraspAttempt grasp;
  grasp.t_s = plant.time_s();
  grasp.head_tilt_deg = head_tilt_deg(plant);
  for (int i = 0; i < 3; ++i) {
    grasp.tcp_from_head_mm[i] = 1000.0 * (tcp[i] - head[i]);
    grasp.head_moved_mm[i] = 1000.0 * (head[i] - released[i]);
  }
  trace.grasps.push_back(grasp);
}

/// What the runtime is handed at a step: the plant's readings, and the expert's command when
/// the bundle's policy is external.
runtime::Observation runtime_input(const sim::Observation& obs,
                                   const std::vector<std::string>& cameras,
                                   std::vector<runtime::CameraImage>& images,
                                   const sim::Action* nominal, bool torque_reset) {
  for (size_t c = 0; c < cameras.size(); ++c) {
    const auto found = obs.images.find(cameras[c]);
    if (found == obs.images.end()) continue;
    images[c] = {found->second.data.data(), found->second.dim(0), found->second.dim(1)};
  }
  runtime::Observation in;
  in.time_s = obs.t_s;
  in.qpos = obs.qpos.data();
  in.qvel = obs.qvel.data();
  in.tactile = obs.tactile.data();
  in.tactile_samples = static_cast<int64_t>(obs.tactile_t.size());
  in.nominal_action = nominal == nullptr ? nullptr : nominal->data();
  in.images = images.data();
  in.num_images = static_cast<int64_t>(images.size());
  in.torque_reset = torque_reset;
  return in;
}

StepTrace step_trace(const runtime::StepResult& result, double t_s, uint8_t label,
                     bool sufficient) {
  StepTrace s;
  s.t_s = t_s;
  s.mode = static_cast<uint8_t>(result.mode);
  s.z = static_cast<uint8_t>(result.z);
  s.probabilities = result.z_probabilities;
  s.smoothed = result.z_smoothed;
  s.label = label;
  s.flags = result.flags;
  s.latency_ms = static_cast<float>(result.latency_ms);
  s.perception_ms = static_cast<float>(result.perception_ms);
  s.policy_ms = static_cast<float>(result.policy_ms);
  s.sufficient = sufficient;
  return s;
}

/// Appends the step to the trace's episode (for the timeline's transform pictures), with a
/// global-camera frame when `keep_frame`.
void record_episode_step(const sim::Observation& obs, const runtime::StepResult& result,
                         const StepTrace& s, bool keep_frame, RolloutTrace& trace) {
  Episode& ep = trace.episode;
  ep.tactile.data.insert(ep.tactile.data.end(), obs.tactile.begin(), obs.tactile.end());
  ep.tactile_t.insert(ep.tactile_t.end(), obs.tactile_t.begin(), obs.tactile_t.end());
  ep.t.push_back(s.t_s);
  ep.labels.push_back(s.label);
  ep.qpos.data.insert(ep.qpos.data.end(), obs.qpos.begin(), obs.qpos.end());
  ep.action.data.insert(ep.action.data.end(), result.action.begin(), result.action.end());
  const auto camera = obs.images.find(kTimelineCamera);
  if (camera != obs.images.end() && keep_frame) trace.frames.push_back({s.t_s, camera->second});
}

void add_video_frame(RolloutVideo& video, const sim::Observation& obs,
                     const std::vector<std::string>& cameras, const runtime::StepResult& result,
                     std::vector<const NdArray<uint8_t>*>& frames) {
  for (size_t c = 0; c < cameras.size(); ++c) {
    const auto found = obs.images.find(cameras[c]);
    frames[c] = found == obs.images.end() ? nullptr : &found->second;
  }
  video.add(frames, obs.t_s, static_cast<int>(result.z), static_cast<int>(result.mode));
}

/// The outcome once the loop ends: the plant's final state, and the episode's shapes.
/// A recovery is a false alarm when the plant's truth has not been failure for this long up to
/// its start: the estimator's EMA and duration filter confirm a failure some 0.2-0.5 s after it
/// starts. Counted once the rollout is over, so that a skate's relabelled start counts.
constexpr double kFalseAlarmLag_s = 1.0;

int64_t count_false_alarms(const RolloutTrace& trace) {
  int64_t false_alarms = 0;
  for (double start_s : trace.recovery_starts_s) {
    const bool after_failure =
        std::any_of(trace.steps.begin(), trace.steps.end(), [&](const StepTrace& s) {
          return s.label == static_cast<uint8_t>(Affordance::kFailure) && s.t_s <= start_s + 1e-9 &&
                 s.t_s >= start_s - kFalseAlarmLag_s;
        });
    false_alarms += after_failure ? 0 : 1;
  }
  return false_alarms;
}

void finish_trace(const sim::UnscrewSim& plant, double end_s, RolloutTrace& trace) {
  trace.randomization = plant.randomization();
  trace.duration_s = end_s;
  trace.success = plant.task_success();
  trace.screw_out = plant.screw_out();
  trace.screw_end_from_tray_mm = head_from_tray_mm(plant);
  trace.deadline_misses = 0;
  trace.sensor_fault_steps = 0;
  trace.safety_limited_steps = 0;
  trace.unsafe_plan_steps = 0;
  for (const auto& s : trace.steps) {
    trace.deadline_misses += (s.flags & runtime::kDeadlineMiss) ? 1 : 0;
    trace.sensor_fault_steps += (s.flags & runtime::kSensorFaults) ? 1 : 0;
    trace.safety_limited_steps += (s.flags & runtime::kSafetyLimited) ? 1 : 0;
    trace.unsafe_plan_steps += (s.flags & runtime::kUnsafePlan) ? 1 : 0;
  }
  trace.perception = score_perception(trace.steps, 1.0 / plant.config().control_rate_hz);
  trace.false_alarms = count_false_alarms(trace);
  const auto recorded = static_cast<int64_t>(trace.episode.t.size());
  trace.episode.qpos.shape = {recorded, sim::kActionDim};
  trace.episode.action.shape = {recorded, sim::kActionDim};
  trace.episode.tactile.shape[0] = static_cast<int64_t>(trace.episode.tactile_t.size());
}

/// Scores a step at which the injected fault was active: its first detection, and any recovery
/// it started.
void score_fault(FaultKind kind, double t_s, const runtime::StepResult& result,
                 bool entered_recovery, RolloutTrace& trace) {
  if (!trace.fault) trace.fault = FaultRecord{kind, t_s, std::nullopt, 0};
  FaultRecord& fault = *trace.fault;
  if (!fault.detected_s && (result.flags & detection_flag(kind))) fault.detected_s = t_s;
  if (entered_recovery) ++fault.false_recoveries;
}

/// Applies SimTruth::relabel_failure_steps to the steps already traced (and recorded).
void relabel_skate(const sim::SimTruth& truth, RolloutTrace& trace) {
  constexpr auto kFailure = static_cast<uint8_t>(Affordance::kFailure);
  // Step 0 stays no-contact, as the simulator's first label always is.
  const size_t traced = trace.steps.size();
  const size_t n = std::min<size_t>(static_cast<size_t>(truth.relabel_failure_steps),
                                    traced > 0 ? traced - 1 : 0);
  for (size_t i = traced - n; i < traced; ++i) trace.steps[i].label = kFailure;
  const size_t recorded = trace.episode.labels.size();
  for (size_t i = recorded - std::min(n, recorded); i < recorded; ++i) {
    trace.episode.labels[i] = kFailure;
  }
}

/// The simulator's controller running the recovery of a bundle whose recovery is external: its
/// recorded lift, from the command the runtime holds, in place of that command.
struct ExternalRecovery {
  runtime::RecoveryTrajectory trajectory;
  runtime::RecoveryPlayer player;
  /// The bundle's actions are the plant's (require_plant_joints), in its order.
  ExternalRecovery()
      : trajectory(runtime::load_recovery_trajectory(sim::default_recovery_path())),
        player(&trajectory,
               runtime::recovery_action_indices(trajectory, sim::UnscrewSim::action_names(),
                                                sim::default_recovery_path()),
               sim::kActionDim) {}
  ExternalRecovery(const ExternalRecovery&) = delete;
  ExternalRecovery& operator=(const ExternalRecovery&) = delete;
  void drive(runtime::StepResult& result, Mode previous) {
    if (result.mode != Mode::kRecovery) return;
    if (previous != Mode::kRecovery) player.start(result.action.data());
    player.next(result.action.data());
  }
};

/// One rollout: the plant, the scripted expert as the external policy, the runtime, and the
/// simulated operator.
/// rollout_<index>.mp4 of every camera at the control rate, with --video; null without.
std::unique_ptr<RolloutVideo> open_video(const ClosedLoopOptions& options,
                                         const sim::SimConfig& config, int64_t index) {
  if (!options.video) return nullptr;
  return std::make_unique<RolloutVideo>(
      rollout_file(options.out_dir, index, ".mp4"), static_cast<int>(config.cameras.size()),
      config.image_height, config.image_width, config.control_rate_hz);
}

RolloutTrace run_one(sim::UnscrewSim& plant, runtime::Runtime& rt, const ClosedLoopOptions& options,
                     int64_t index, bool keep_trace) {
  const std::vector<std::string>& cameras = rt.info().cameras;
  const bool learned = rt.info().policy != "external";
  std::vector<runtime::CameraImage> images(cameras.size());
  const sim::SimConfig& config = plant.config();
  RolloutTrace trace;
  trace.index = index;
  trace.seed = sim::derive_seed(options.seed, static_cast<uint64_t>(index));
  trace.episode = sim::sim_episode_header(config, options.torque);
  const sim::Observation* obs = &plant.reset(trace.seed, options.torque);
  sim::ScriptedExpert expert(plant, sim::derive_seed(trace.seed, 7), sim::ExpertMode::kClosedLoop);
  const TactileGeometry skin = sim::sim_tactile_geometry(config.tactile);
  FaultInjector injector(options.fault, skin.sensors, skin.taxels * skin.axes);
  const runtime::Status reset = rt.reset();
  if (!reset.ok()) throw Error(runtime_error("runtime reset", reset));
  runtime::StepResult result = rt.make_result();

  std::unique_ptr<RolloutRecording> recording =
      options.record ? std::make_unique<RolloutRecording>(
                           rollout_file(options.out_dir, index, ".hdf5"), trace.episode, skin, *obs)
                     : nullptr;
  std::unique_ptr<RolloutVideo> video = open_video(options, config, index);
  std::vector<const NdArray<uint8_t>*> video_frames(config.cameras.size());

  // A bundle whose recovery is external leaves it to the robot's controller: here the
  // simulator's, which replays its own recorded lift and says when it is done.
  std::optional<ExternalRecovery> own_recovery;
  if (rt.info().recovery == "external") own_recovery.emplace();
  sim::TorqueCondition torque = options.torque;
  const double dt = 1.0 / config.control_rate_hz;
  // Two timeline frames a second are plenty, whatever the render rate.
  const int64_t frame_stride =
      std::max<int64_t>(config.render_every_steps, std::lround(config.control_rate_hz / 2.0));
  const auto max_steps = static_cast<int64_t>(std::ceil(options.max_duration_s / dt));
  double await_since_s = -1.0;
  double success_since_s = -1.0;
  Mode previous = Mode::kPolicy;
  LoopPacer pacer(config.control_rate_hz);
  for (int64_t k = 0; k < max_steps; ++k) {
    if (options.realtime) pacer.wait();
    const double t = obs->t_s;
    // The operator resets the torque once the arm has waited at the safe pose long enough,
    // and the expert starts over when the runtime hands control back.
    bool torque_reset = false;
    if (previous == Mode::kAwaitReset) {
      if (await_since_s < 0.0) await_since_s = t;
      if (t - await_since_s >= options.reset_delay_s) {
        plant.set_torque_condition(sim::TorqueCondition::kSufficient);
        torque = sim::TorqueCondition::kSufficient;
        torque_reset = true;
        await_since_s = -1.0;
        if (!learned) expert.restart(plant);
        ++trace.torque_resets;
      }
    }
    sim::Action nominal{};
    if (!learned) nominal = expert.act(plant);
    runtime::Observation in =
        runtime_input(*obs, cameras, images, learned ? nullptr : &nominal, torque_reset);
    in.recovery_done = own_recovery && own_recovery->player.done();
    const bool fault_active = injector.apply(t, in);
    const runtime::Status status = rt.step(in, &result);
    if (!status.ok()) throw Error(runtime_error("runtime step " + std::to_string(k), status));
    if (own_recovery) own_recovery->drive(result, previous);
    const auto label = static_cast<uint8_t>(k == 0 ? Affordance::kNoContact : plant.truth().label);
    relabel_skate(plant.truth(), trace);
    const bool entered_recovery = result.mode == Mode::kRecovery && previous == Mode::kPolicy;
    if (entered_recovery) {
      ++trace.recoveries;
      trace.recovery_starts_s.push_back(t);
    }
    if (fault_active) score_fault(options.fault.kind, t, result, entered_recovery, trace);
    previous = result.mode;
    if (video) add_video_frame(*video, *obs, config.cameras, result, video_frames);
    if (recording) recording->step(*obs, result.action);
    trace.steps.push_back(
        step_trace(result, t, label, torque == sim::TorqueCondition::kSufficient));
    if (keep_trace) {
      record_episode_step(*obs, result, trace.steps.back(), k % frame_stride == 0, trace);
    }

    std::array<float, sim::kActionDim> action{};
    std::copy(result.action.begin(), result.action.end(), action.begin());
    obs = &plant.step(action);
    track_seat(plant, dt, trace);
    track_grasp(plant, action, dt, trace);
    if (plant.task_success()) {
      if (success_since_s < 0.0) success_since_s = obs->t_s;
      if (obs->t_s - success_since_s >= options.success_hold_s) break;
    } else {
      success_since_s = -1.0;
    }
  }
  if (video) video->finish();
  finish_trace(plant, obs->t_s, trace);
  if (recording) recording->close(trace);
  return trace;
}

}  // namespace

void ClosedLoopOptions::validate(int64_t plant_sensors) const {
  if (bundle_dir.empty()) throw OptionError("bundle_dir", "a bundle folder is required");
  if (out_dir.empty()) throw OptionError("out_dir", "an output folder is required");
  if (rollouts < 1) {
    throw OptionError("rollouts", "expected a count >= 1, found " + std::to_string(rollouts));
  }
  if (workers < 1) throw OptionError("workers", "expected >= 1, found " + std::to_string(workers));
  if (!(reset_delay_s >= 0.0)) {
    throw OptionError("reset_delay_s",
                      "expected seconds >= 0, found " + std::to_string(reset_delay_s));
  }
  if (!(max_duration_s > 0.0)) {
    throw OptionError("max_duration_s",
                      "expected seconds > 0, found " + std::to_string(max_duration_s));
  }
  fault.validate(plant_sensors);
}

FaultSummary summarize_faults(const std::vector<RolloutRecord>& rollouts) {
  FaultSummary s;
  std::vector<double> latencies_ms;
  for (const RolloutRecord& r : rollouts) {
    if (!r.fault) continue;
    ++s.injected;
    s.successes += r.success ? 1 : 0;
    s.false_recoveries += r.fault->false_recoveries;
    if (const auto latency = r.fault->latency_ms()) {
      ++s.detected;
      latencies_ms.push_back(*latency);
    }
  }
  if (!latencies_ms.empty()) {
    s.latency_p50_ms = percentile(latencies_ms, 50.0);
    s.latency_max_ms = *std::max_element(latencies_ms.begin(), latencies_ms.end());
  }
  return s;
}

namespace {

/// The plant as the loop runs it: the bundle's rates checked against the simulator's, and the
/// cameras the policy, the timeline and the video need.
/// Error unless the bundle's estimator was trained on the simulated skin: its counts and its
/// taxel layout (the SA images come from the layout).
void require_plant_skin(const TactileGeometry& trained, const sim::TactileConfig& plant,
                        const std::string& bundle_dir) {
  const TactileGeometry simulated = sim::sim_tactile_geometry(plant);
  if (trained.same_counts(simulated) && trained.layout_mm == simulated.layout_mm) return;
  throw Error(bundle_dir + "/manifest.json: io.tactile.geometry: expected the simulator's skin (" +
              simulated.text() + ", samples " + shape_string(simulated.sample_shape()) +
              "; sim.tactile.sensors, pattern, taxels, pitch_mm, axes), found " +
              (trained.same_counts(simulated)
                   ? "the same counts with another taxel layout"
                   : trained.text() + ", samples " + shape_string(trained.sample_shape())));
}

/// Error unless the bundle drives the simulator's joints, by name and in order.
void require_plant_joints(const runtime::RuntimeInfo& info, const std::string& bundle_dir) {
  const std::vector<std::string>& names = sim::UnscrewSim::action_names();
  if (info.joint_names == names && info.action_names == names) return;
  throw Error(bundle_dir + "/manifest.json: io.robot: expected the simulator's " +
              std::to_string(names.size()) + " joints and actions (" + names_text(names) +
              "), found " + std::to_string(info.joint_names.size()) + " joints (" +
              names_text(info.joint_names) + ") and " + std::to_string(info.action_dim) +
              " actions (" + names_text(info.action_names) + ")");
}

sim::SimConfig loop_sim_config(const sim::SimConfig& base_config, const runtime::RuntimeInfo& info,
                               const ClosedLoopOptions& options) {
  require_plant_joints(info, options.bundle_dir);
  sim::SimConfig config = base_config;
  if (info.control_rate_hz != config.control_rate_hz ||
      info.tactile_rate_hz != config.tactile.rate_hz) {
    throw Error(options.bundle_dir + "/manifest.json: io rates: expected the simulator's " +
                std::to_string(config.control_rate_hz) + " Hz control and " +
                std::to_string(config.tactile.rate_hz) + " Hz tactile, found " +
                std::to_string(info.control_rate_hz) + " Hz and " +
                std::to_string(info.tactile_rate_hz) + " Hz");
  }
  // A learned policy sees every camera at every step; the external scripted policy needs no
  // images, and the timeline wants a few global-camera frames.
  const bool learned = info.policy != "external";
  config.cameras = info.cameras;
  const auto add_camera = [&config](const std::string& camera) {
    if (std::find(config.cameras.begin(), config.cameras.end(), camera) == config.cameras.end()) {
      config.cameras.push_back(camera);
    }
  };
  if (options.timeline) add_camera(kTimelineCamera);
  if (options.video) {
    for (const auto& camera : base_config.cameras) add_camera(camera);
  }
  config.render = learned || options.timeline || options.video;
  config.render_every_steps = learned || options.video
                                  ? 1
                                  : static_cast<int64_t>(std::lround(config.control_rate_hz / 2.0));
  return config;
}

LatencyStats latency_stats(const std::vector<double>& times_ms) {
  LatencyStats stats;
  stats.p50_ms = percentile(times_ms, 50.0);
  stats.p99_ms = percentile(times_ms, 99.0);
  stats.max_ms = times_ms.empty() ? 0.0 : *std::max_element(times_ms.begin(), times_ms.end());
  stats.steps = static_cast<int64_t>(times_ms.size());
  return stats;
}

/// Every step time of every rollout, in rollout order.
struct StepTimes {
  std::vector<double> step, perception, policy;
  void add(const RolloutTrace& trace) {
    for (const auto& s : trace.steps) {
      step.push_back(s.latency_ms);
      perception.push_back(s.perception_ms);
      if (s.policy_ms > 0.0f) policy.push_back(s.policy_ms);
    }
  }
  void append(const StepTimes& other) {
    step.insert(step.end(), other.step.begin(), other.step.end());
    perception.insert(perception.end(), other.perception.begin(), other.perception.end());
    policy.insert(policy.end(), other.policy.begin(), other.policy.end());
  }
};

Json faults_json(const ClosedLoopSummary& s) {
  const FaultSummary f = summarize_faults(s.rollouts);
  const int64_t failures = f.injected - f.successes;
  return {{"kind", enum_name(s.fault.kind)},
          {"at_s", s.fault.at_s},
          {"for_s", s.fault.for_s},
          {"sensor", s.fault.sensor},
          {"injected", f.injected},
          {"detected", f.detected},
          {"detection_latency_ms",
           {{"p50", json_or_null(f.latency_p50_ms)}, {"max", json_or_null(f.latency_max_ms)}}},
          {"false_recoveries", f.false_recoveries},
          {"outcomes",
           {{"success", f.successes},
            {"failure", failures},
            {"success_rate", f.injected > 0 ? Json(static_cast<double>(f.successes) /
                                                   static_cast<double>(f.injected))
                                            : Json(nullptr)}}},
          {"on_sensor_fault", s.on_sensor_fault}};
}

}  // namespace

Json to_json(const ClosedLoopSummary& s) {
  Json rollouts = Json::array();
  for (const RolloutRecord& record : s.rollouts) rollouts.push_back(to_json(record));
  Json summary{{"policy", s.policy},
               {"bundle", s.bundle_dir},
               {"estimator", s.estimator},
               {"torque", sim::torque_condition_name(s.torque)},
               {"recovery", s.recovery},
               {"num_rollouts", s.rollouts.size()},
               {"seed", s.seed},
               {"success_rate", s.success_rate},
               {"recoveries", s.recoveries},
               {"false_alarms", s.false_alarms},
               {"latency_ms",
                {{"p50", s.step_latency.p50_ms},
                 {"p99", s.step_latency.p99_ms},
                 {"max", s.step_latency.max_ms}}},
               {"latency_note",
                "wall time of runtime step() on 1 thread: perception (tactile transform, "
                "estimator, filter) + mode switch + the learned policy if any"},
               {"perception_latency_ms",
                {{"p50", s.perception_latency.p50_ms}, {"p99", s.perception_latency.p99_ms}}},
               {"policy_latency_ms",
                {{"p50", s.policy_latency.p50_ms},
                 {"p99", s.policy_latency.p99_ms},
                 {"steps", s.policy_latency.steps}}},
               {"deadline_ms", s.deadline_ms},
               {"realtime", s.realtime},
               {"deadline_misses", s.deadline_misses},
               {"sensor_fault_steps", s.sensor_fault_steps},
               {"safety_limited_steps", s.safety_limited_steps},
               {"unsafe_plan_steps", s.unsafe_plan_steps},
               {"perception", to_json(s.perception)},
               {"operator_reset_delay_s", s.reset_delay_s},
               {"max_duration_s", s.max_duration_s},
               {"versions", {{"craft", CRAFT_VERSION}}},
               {"sim_config", sim::to_json(s.sim_config)},
               {"rollouts", rollouts}};
  if (s.fault.kind != FaultKind::kNone) summary["faults"] = faults_json(s);
  return summary;
}

ClosedLoopSummary run_closed_loop_rollouts(const sim::SimConfig& base_config,
                                           const ClosedLoopOptions& options) {
  options.validate(sim::sim_tactile_geometry(base_config.tactile).sensors);
  // Load once up front so that a bad bundle fails before any simulation starts.
  std::vector<std::unique_ptr<runtime::Runtime>> runtimes;
  runtimes.push_back(load_runtime(options));
  const int workers = sim::parallel_workers(options.workers, options.rollouts);
  while (static_cast<int>(runtimes.size()) < workers) runtimes.push_back(load_runtime(options));
  const runtime::RuntimeInfo info = runtimes.front()->info();
  if (options.require_external_policy && info.policy != "external") {
    throw OptionError("require_external_policy", "the bundle " + options.bundle_dir +
                                                     " has the learned policy '" + info.policy +
                                                     "'; export one with the scripted policy");
  }
  const BundleSettings bundle = bundle_settings(options.bundle_dir);
  const sim::SimConfig config = loop_sim_config(base_config, info, options);
  require_plant_skin(bundle.skin, config.tactile, options.bundle_dir);
  ClosedLoopOptions loop = options;
  if (loop.fault.full_scale_ut == 0.0) {
    loop.fault.full_scale_ut = bundle.sensor_health.saturation_high_ut;
  }

  make_dirs(options.out_dir);
  ClosedLoopSummary summary;
  summary.rollouts.resize(static_cast<size_t>(options.rollouts));
  std::vector<StepTimes> times(static_cast<size_t>(options.rollouts));
  Progress progress("rollout", options.rollouts, "rollout", options.progress);
  sim::run_parallel(config, options.rollouts, workers, progress,
                    [&](sim::UnscrewSim& plant, int worker, int64_t i) {
                      RolloutTrace trace = run_one(plant, *runtimes[static_cast<size_t>(worker)],
                                                   loop, i, options.timeline);
                      times[static_cast<size_t>(i)].add(trace);
                      if (options.timeline) {
                        trace.timeline = rollout_file(options.out_dir, i, "_timeline.png");
                        render_rollout_timeline(trace, bundle.transform, trace.timeline);
                      }
                      if (options.video) trace.video = rollout_file(options.out_dir, i, ".mp4");
                      summary.rollouts[static_cast<size_t>(i)] = trace;
                    });

  StepTimes all;
  int64_t successes = 0;
  for (size_t i = 0; i < summary.rollouts.size(); ++i) {
    const RolloutRecord& r = summary.rollouts[i];
    successes += r.success ? 1 : 0;
    summary.recoveries += r.recoveries;
    summary.false_alarms += r.false_alarms;
    summary.deadline_misses += r.deadline_misses;
    summary.sensor_fault_steps += r.sensor_fault_steps;
    summary.safety_limited_steps += r.safety_limited_steps;
    summary.unsafe_plan_steps += r.unsafe_plan_steps;
    summary.perception.add(r.perception);
    all.append(times[i]);
  }
  summary.policy =
      info.policy == "external" ? "scripted (external, through the runtime)" : info.policy;
  summary.bundle_dir = options.bundle_dir;
  summary.estimator = info.estimator;
  summary.torque = options.torque;
  summary.recovery = options.recovery && bundle.recovery_enabled;
  summary.seed = options.seed;
  summary.success_rate = static_cast<double>(successes) / static_cast<double>(options.rollouts);
  summary.step_latency = latency_stats(all.step);
  summary.perception_latency = latency_stats(all.perception);
  summary.policy_latency = latency_stats(all.policy);
  summary.deadline_ms = options.deadline_ms;
  summary.realtime = options.realtime;
  summary.reset_delay_s = options.reset_delay_s;
  summary.max_duration_s = options.max_duration_s;
  summary.sim_config = config;
  summary.fault = loop.fault;
  summary.on_sensor_fault = info.on_sensor_fault;
  write_json_atomic(options.out_dir + "/summary.json", to_json(summary));
  return summary;
}

}  // namespace craft::rollout
