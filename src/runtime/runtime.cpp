// The robot runtime behind include/craft/runtime.h: the streaming tactile transform (the same
// code as training), the affordance estimator, the EMA + duration filter, the hierarchical
// mode switch, the recovery (replayed, or the user's), the safety limits and, for
// learned-policy bundles, the ACT/CACT policy with its chunk queue or temporal ensemble. The one
// torch translation unit of the runtime.

#include "craft/runtime.h"

#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>

#include "core/compute.h"
#include "core/error.h"
#include "core/text.h"
#include "estimator/estimator_config.h"
#include "estimator/estimator_input.h"
#include "estimator/estimator_model.h"
#include "estimator/online_filter.h"
#include "estimator/perception.h"
#include "models/state_dict.h"
#include "policy/act_policy.h"
#include "policy/policy_config.h"
#include "runtime/bundle.h"
#include "runtime/manifest.h"
#include "runtime/mode_switch.h"
#include "runtime/recovery.h"
#include "runtime/safety.h"
#include "runtime/sensor_health.h"
#include "signals/tactile.h"

namespace craft::runtime {

namespace {

/// An entry of the last command that nothing has commanded yet.
constexpr float kNoCommand = std::numeric_limits<float>::quiet_NaN();

bool all_finite(const float* values, int64_t n) {
  for (int64_t i = 0; i < n; ++i) {
    if (!std::isfinite(values[i])) return false;
  }
  return true;
}

Status status_from_exception(const std::exception& e, StatusCode code) {
  return Status{code, e.what()};
}

/// Loads a named-tensor file into `module` after checking its tensors against the manifest.
void load_checked_weights(torch::nn::Module& module, const std::string& path,
                          const TensorShapes& expected) {
  const models::NamedTensors weights = models::load_named_tensors(path);
  check_tensor_shapes(expected, models::tensor_shapes(weights), path);
  models::load_module_state(module, weights, path);
  module.eval();
}

RuntimeInfo info_of(const BundleManifest& m, const std::string& dir) {
  RuntimeInfo info;
  info.bundle_dir = dir;
  info.action_dim = m.io.robot.action_dim();
  info.control_rate_hz = m.io.control_rate_hz;
  info.tactile_rate_hz = m.io.tactile_rate_hz;
  info.estimator = m.models.estimator.type;
  info.policy = m.models.policy.type;
  info.recovery = enum_name(m.recovery.type);
  info.joint_names = m.io.robot.joint_names;
  info.action_names = m.io.robot.action_names;
  for (const RobotCamera& c : m.io.robot.cameras) {
    info.robot_cameras.push_back({c.name, c.height, c.width});
  }
  info.class_names = m.io.classes;
  info.tactile_sample_shape = m.io.tactile.geometry.sample_shape();
  info.tactile_sensor_names = m.io.tactile.geometry.names;
  info.tactile_channels = m.io.tactile.geometry.values_per_sample();
  info.on_sensor_fault = enum_name(m.sensor_health.on_fault);
  return info;
}

}  // namespace

/// The tactile half of a step: the sensors' health around the estimator's perception unit.
/// Holds no command logic.
struct Sensing {
  std::optional<estimator::Perception> perception;
  SensorHealthMonitor health;
  bool stale = false;  ///< a sensor fault fed the history: restart it when healthy

  void load(const BundleManifest& m, const std::string& dir);
  void reset();
  /// Returns false while a sensor is unhealthy (the filter then holds its state).
  bool perceive(const Observation& obs, StepResult& result);
};

void Sensing::load(const BundleManifest& m, const std::string& dir) {
  const std::string manifest_path = dir + "/" + kManifestName;
  const TactileGeometry& geometry = m.io.tactile.geometry;
  const EstimatorEntry& entry = m.models.estimator;
  const std::string config_path = dir + "/" + entry.config;
  const estimator::EstimatorConfig config =
      estimator::estimator_config_from_json(load_json_file(config_path), config_path);
  const double rate_hz = m.io.tactile_rate_hz;
  const auto expected_shape = estimator::estimator_sample_shape(
      config.signals, rate_hz, geometry, estimator::estimator_input_for(config.model), config_path);
  if (expected_shape != entry.input.shape) {
    throw Error(manifest_path + ": models.estimator.input.shape: expected " +
                shape_string(expected_shape) + " (the transform at " + number_text(rate_hz) +
                " Hz), found " + shape_string(entry.input.shape));
  }
  estimator::EstimatorNet net = estimator::make_estimator_net(config.model, entry.input.shape);
  load_checked_weights(*net.module, dir + "/" + entry.weights, entry.tensors);
  perception.emplace(config, std::move(net), rate_hz, geometry, m.filter);
  health = SensorHealthMonitor(m.sensor_health, geometry.values_per_sample(), rate_hz);
}

void Sensing::reset() {
  perception->restart();
  health.reset();
  stale = false;
}

bool Sensing::perceive(const Observation& obs, StepResult& result) {
  const int64_t n = obs.tactile_samples;
  const bool usable =
      n > 0 && all_finite(obs.tactile, n * perception->geometry().values_per_sample());
  if (n == 0) {
    result.flags |= kTactileMissing;
  } else if (!usable) {
    // A corrupt packet is dropped whole: the history must stay finite for later frames.
    result.flags |= kNonFiniteInput | kTactileMissing;
  }
  const uint32_t faults = health.update(obs.time_s, usable ? obs.tactile : nullptr, usable ? n : 0,
                                        result.channel_health.data());
  result.flags |= faults;
  if (faults != 0) {
    stale = true;
    return false;
  }
  if (stale) {
    perception->restart();
    stale = false;
  }
  const estimator::PerceptionStep step =
      perception->step(usable ? obs.tactile : nullptr, usable ? n : 0, obs.time_s);
  if (step == estimator::PerceptionStep::kWarmingUp) result.flags |= kWarmingUp;
  if (step == estimator::PerceptionStep::kNonFiniteOutput) result.flags |= kNonFiniteOutput;
  return true;
}

struct Runtime::Impl {
  RuntimeInfo info;
  RuntimeOptions options;
  Sensing sensing;
  ModeSwitch modes;
  RecoveryKind recovery_kind = RecoveryKind::kExternal;
  RecoveryTrajectory recovery;
  RecoveryPlayer player;
  SafetyLimiter safety;
  std::optional<policy::ActPolicy> policy;  ///< learned-policy bundles only
  std::vector<float> planned;               ///< [chunk, A] the policy's actions ahead
  /// Per action entry, the qpos entry of the same name (-1: none): what "hold where the robot
  /// is" means before any command exists.
  std::vector<int64_t> action_joint;
  /// The last command; NaN for an entry not commanded since reset() (kNoCommand).
  std::vector<float> last_action;
  int64_t deadline_misses = 0;
  bool stopped = false;  ///< on_fault "stop" met a fault: hold until reset()

  int64_t joints() const { return static_cast<int64_t>(info.joint_names.size()); }
  void load(const std::string& dir);
  void load_recovery(const BundleManifest& m, const std::string& dir);
  void load_policy(const PolicyEntry& entry, const std::string& dir);
  void reset();
  void step(const Observation& obs, StepResult& result);
  /// During an external recovery the last command is where the robot is: each entry's joint
  /// in qpos (the others keep theirs).
  void follow_the_robot(const Observation& obs);
  /// Before an entry has been commanded, holding it means holding where the robot is: its
  /// joint's finite qpos, else a finite external command.
  void seed_unknown_commands(const Observation& obs);
  /// Error naming the entry when the command to hold is not known (NaN): nothing to hold yet.
  void require_known_command() const;
  /// This step's command into result.action, by mode, faults and the policy, within the limits.
  void command(const Observation& obs, const ModeTransition& transition, bool healthy, bool hold,
               StepResult& result);
  /// The learned policy's action for this step into `action`; false (and flags set) when it
  /// must hold instead.
  bool run_policy(const Observation& obs, float* action, uint32_t& flags);
  /// The safety limits on the command in `action`; `from_policy`: the rest of the policy's
  /// chunk is checked too, and dropped when the bundle holds on a violation.
  void limit(float* action, Mode mode, bool from_policy, uint32_t& flags);
};

void Runtime::Impl::load_policy(const PolicyEntry& entry, const std::string& dir) {
  const std::string config_path = dir + "/" + entry.config;
  const policy::PolicyRunConfig config =
      policy::policy_run_config_from_json(load_json_file(config_path), config_path);
  const models::ActOptions& model = config.model;
  if (model.action_dim != info.action_dim || model.qpos_dim != joints() ||
      (model.qvel_dim != 0 && model.qvel_dim != joints())) {
    throw Error(config_path + ": model.action_dim/qpos_dim/qvel_dim: expected " +
                std::to_string(info.action_dim) + "/" + std::to_string(joints()) + "/0 or " +
                std::to_string(joints()) + " (the bundle's actions and joints: " +
                names_text(info.joint_names) + "), found " + std::to_string(model.action_dim) +
                "/" + std::to_string(model.qpos_dim) + "/" + std::to_string(model.qvel_dim));
  }
  const estimator::Perception& perception = *sensing.perception;
  const signals::TactileTransformConfig& signals = perception.config().signals;
  const int64_t images = signals.sa_images(perception.geometry());
  if (model.sa_sensors != 0 && model.sa_sensors != images) {
    throw Error(config_path + ": model.sa_sensors: expected 0 or " + std::to_string(images) +
                " (the SA images of the bundle's skin, " + perception.geometry().text() +
                "), found " + std::to_string(model.sa_sensors));
  }
  if (model.sa_sensors > 0 &&
      (model.sa_height != signals.sa_height || model.sa_width != signals.sa_width)) {
    throw Error(config_path + ": model.sa_height/sa_width: expected the transform's " +
                std::to_string(signals.sa_height) + "x" + std::to_string(signals.sa_width) +
                ", found " + std::to_string(model.sa_height) + "x" +
                std::to_string(model.sa_width));
  }
  if ((config.policy.relative_actions() || config.policy.hold_first_query) &&
      info.action_names != info.joint_names) {
    throw Error(config_path +
                ": policy.action_frame/hold_first_query: expected the bundle's "
                "commands to be its joints in their order (qpos is taken as a "
                "command), found commands " +
                names_text(info.action_names) + " of joints " + names_text(info.joint_names));
  }
  policy.emplace(model, config.policy, "cpu");
  load_checked_weights(*policy->module(), dir + "/" + entry.weights, entry.tensors);
  policy->reset();
  info.cameras = model.cameras;
  planned.assign(static_cast<size_t>(model.chunk_size * model.action_dim), 0.0f);
}

void Runtime::Impl::load_recovery(const BundleManifest& m, const std::string& dir) {
  recovery_kind = m.recovery.type;
  if (recovery_kind == RecoveryKind::kExternal) return;
  const std::string path = dir + "/" + m.recovery.file;
  recovery = load_recovery_trajectory(path);
  player = RecoveryPlayer(&recovery, recovery_action_indices(recovery, info.action_names, path),
                          info.action_dim);
}

void Runtime::Impl::load(const std::string& dir) {
  const BundleManifest m = read_manifest(dir);
  const std::string manifest_path = dir + "/" + kManifestName;
  if (!m.has_backend("libtorch")) {
    throw NotImplementedError(manifest_path + ": backends [\"" + join(m.backends, "\", \"") +
                              "\"]: this runtime runs the libtorch weights, which an ONNX-only "
                              "bundle lacks (export without --onnx-only); running its ONNX "
                              "models in the C++ runtime");
  }
  if (m.models.policy.type != "external" && m.models.policy.type != "act") {
    throw NotImplementedError(manifest_path + ": models.policy.type \"" + m.models.policy.type +
                              "\" in the runtime (known: external, act)");
  }
  if (m.io.robot.action_dim() == 0 &&
      (m.models.policy.learned() || m.recovery.type != RecoveryKind::kExternal)) {
    throw Error(manifest_path +
                ": io.robot.action_names: expected the action entries a learned policy or a "
                "recovery trajectory commands, found none");
  }
  info = info_of(m, dir);
  sensing.load(m, dir);
  ModeSwitchConfig mode_config = m.mode_switch;
  mode_config.recovery_enabled = mode_config.recovery_enabled && options.recovery_enabled;
  modes = ModeSwitch(mode_config);
  load_recovery(m, dir);
  safety = SafetyLimiter(m.safety, info.action_names, manifest_path);
  info.safety = safety.enabled() ? enum_name(m.safety.on_violation) : "off";
  action_joint.clear();
  for (const std::string& name : info.action_names) {
    const auto it = std::find(info.joint_names.begin(), info.joint_names.end(), name);
    action_joint.push_back(it == info.joint_names.end() ? -1 : it - info.joint_names.begin());
  }
  last_action.assign(static_cast<size_t>(info.action_dim), kNoCommand);
  if (m.models.policy.learned()) load_policy(m.models.policy, dir);
}

void Runtime::Impl::reset() {
  sensing.reset();
  modes.reset();
  stopped = false;
  std::fill(last_action.begin(), last_action.end(), kNoCommand);
  if (policy) policy->reset();
}

bool Runtime::Impl::run_policy(const Observation& obs, float* action, uint32_t& flags) {
  const models::ActOptions& model = policy->model_options();
  policy::PolicyObservation in;
  const auto cameras = static_cast<int64_t>(model.cameras.size());
  if (obs.num_images < cameras || (cameras > 0 && !obs.images)) {
    flags |= kImageMissing;
    return false;
  }
  for (int64_t c = 0; c < cameras; ++c) {
    const CameraImage& image = obs.images[c];
    if (!image.rgb || image.height <= 0 || image.width <= 0) {
      flags |= kImageMissing;
      return false;
    }
    in.images.push_back(torch::from_blob(const_cast<uint8_t*>(image.rgb),
                                         {image.height, image.width, 3}, torch::kUInt8));
  }
  in.qpos = torch::from_blob(const_cast<float*>(obs.qpos), {joints()}, torch::kFloat);
  if (model.qvel_dim > 0) {
    if (!obs.qvel) {
      flags |= kNonFiniteInput;
      return false;
    }
    in.qvel = torch::from_blob(const_cast<float*>(obs.qvel), {joints()}, torch::kFloat);
  }
  const signals::TactileStepOutput& features = sensing.perception->features();
  if (model.sa_sensors > 0) {
    if (features.sa_images.data.empty()) {
      flags |= kTactileMissing;
      return false;
    }
    in.sa = torch::from_blob(const_cast<float*>(features.sa_images.data.data()),
                             features.sa_images.shape, torch::kFloat);
  }
  if (model.affordance_token) {
    // The confirmed z (after the EMA and duration filter) as one-hot, or the smoothed
    // probabilities; the policy config says which its training matched.
    const estimator::AffordanceFilter& filter = sensing.perception->filter();
    torch::Tensor z = torch::zeros({kNumAffordances});
    if (policy->config().affordance_input == policy::AffordanceInput::kOneHot) {
      z[filter.state()] = 1.0f;
    } else {
      for (int k = 0; k < kNumAffordances; ++k) {
        z[k] = static_cast<float>(filter.smoothed()[static_cast<size_t>(k)]);
      }
    }
    in.affordance = z;
  }
  c10::InferenceMode inference;
  const torch::Tensor out = policy->select_action(in).contiguous();
  const float* a = out.data_ptr<float>();
  if (!all_finite(a, info.action_dim)) {
    flags |= kNonFiniteOutput;
    return false;
  }
  std::copy(a, a + info.action_dim, action);
  return true;
}

void Runtime::Impl::limit(float* action, Mode mode, bool from_policy, uint32_t& flags) {
  if (!safety.enabled()) return;
  int64_t ahead = 0;
  if (from_policy) {
    ahead = policy->planned_actions(planned.data(), policy->model_options().chunk_size);
  }
  // The recovery is the safe behaviour: it is clamped, never held.
  const uint32_t found = safety.apply(action, last_action.data(), planned.data(), ahead,
                                      /*clamp_only=*/mode != Mode::kPolicy);
  flags |= found;
  if ((found & kUnsafePlan) && from_policy && safety.config().on_violation == SafetyAction::kHold) {
    policy->reset();
  }
}

void Runtime::Impl::command(const Observation& obs, const ModeTransition& transition, bool healthy,
                            bool hold, StepResult& result) {
  const int64_t dim = info.action_dim;
  float* action = result.action.data();
  if (stopped) {
    require_known_command();
    std::copy(last_action.begin(), last_action.end(), action);
    result.flags |= kSafeStop | kHeld;
    return;
  }
  if (transition.mode == Mode::kRecovery && recovery_kind == RecoveryKind::kExternal) {
    // The user's controller drives: the command follows the robot, so that the awaited reset
    // holds where that recovery ended, not where it began.
    if (obs.qpos && all_finite(obs.qpos, joints())) follow_the_robot(obs);
    require_known_command();
    std::copy(last_action.begin(), last_action.end(), action);
    return;
  }
  if (transition.mode != Mode::kPolicy) {
    // The replay runs on even through bad inputs: it is the safe behaviour.
    if (recovery_kind == RecoveryKind::kTrajectory) {
      player.next(action);
      limit(action, transition.mode, false, result.flags);
    } else {
      require_known_command();
      std::copy(last_action.begin(), last_action.end(), action);
    }
    return;
  }
  hold = hold || (!healthy && sensing.health.config().on_fault == FaultAction::kHold);
  bool commanded = false;
  if (!hold && policy) {
    const auto policy_start = std::chrono::steady_clock::now();
    commanded = run_policy(obs, action, result.flags);
    result.policy_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - policy_start)
            .count();
  } else if (!hold && obs.nominal_action) {
    std::copy(obs.nominal_action, obs.nominal_action + dim, action);
    commanded = true;
  }
  if (!commanded) {
    require_known_command();
    std::copy(last_action.begin(), last_action.end(), action);
    result.flags |= kHeld;
    return;
  }
  limit(action, transition.mode, policy.has_value(), result.flags);
}

void Runtime::Impl::follow_the_robot(const Observation& obs) {
  for (size_t i = 0; i < action_joint.size(); ++i) {
    if (action_joint[i] >= 0) last_action[i] = obs.qpos[action_joint[i]];
  }
}

void Runtime::Impl::seed_unknown_commands(const Observation& obs) {
  for (size_t i = 0; i < action_joint.size(); ++i) {
    if (std::isfinite(last_action[i])) continue;
    const int64_t j = action_joint[i];
    if (j >= 0 && obs.qpos && std::isfinite(obs.qpos[j])) {
      last_action[i] = obs.qpos[j];
    } else if (obs.nominal_action && std::isfinite(obs.nominal_action[i])) {
      last_action[i] = obs.nominal_action[i];
    }
  }
}

void Runtime::Impl::require_known_command() const {
  for (size_t i = 0; i < last_action.size(); ++i) {
    if (std::isfinite(last_action[i])) continue;
    throw Error("Runtime::step: " + info.bundle_dir + ": no command to hold yet for " +
                info.action_names[i] +
                (action_joint[i] >= 0
                     ? ": its joint's qpos is not finite (check the joint encoders)"
                     : ": it is no joint of qpos, and no command has been given for it yet (pass "
                       "a finite nominal_action, or let the policy's first step command it)"));
  }
}

void Runtime::Impl::step(const Observation& obs, StepResult& result) {
  const auto start = std::chrono::steady_clock::now();
  result.flags = 0;
  bool hold = false;
  if ((obs.qpos && !all_finite(obs.qpos, joints())) ||
      (obs.qvel && !all_finite(obs.qvel, joints())) ||
      (obs.nominal_action && !all_finite(obs.nominal_action, info.action_dim))) {
    result.flags |= kNonFiniteInput;
    hold = true;
  }
  const bool healthy = sensing.perceive(obs, result);
  if (!healthy && sensing.health.config().on_fault == FaultAction::kStop) stopped = true;
  const auto perceived = std::chrono::steady_clock::now();
  result.perception_ms = std::chrono::duration<double, std::milli>(perceived - start).count();
  result.policy_ms = 0.0;

  seed_unknown_commands(obs);
  const bool recovery_done =
      recovery_kind == RecoveryKind::kTrajectory ? player.done() : obs.recovery_done;
  const ModeTransition transition =
      modes.update(sensing.perception->filter().state(), recovery_done, obs.torque_reset,
                   healthy && !sensing.health.suspect() && !stopped);
  if (transition.entered_recovery && recovery_kind == RecoveryKind::kTrajectory) {
    player.start(last_action.data());
  }
  if (transition.resumed) {
    sensing.perception->restart();
    if (policy) policy->reset();
  }
  command(obs, transition, healthy, hold, result);
  std::copy(result.action.begin(), result.action.end(), last_action.begin());

  result.mode = transition.mode;
  result.z_probabilities = sensing.perception->probabilities();
  for (int k = 0; k < kNumAffordances; ++k) {
    result.z_smoothed[static_cast<size_t>(k)] =
        static_cast<float>(sensing.perception->filter().smoothed()[static_cast<size_t>(k)]);
  }
  result.z = sensing.perception->filter().state();
  result.recoveries = modes.recoveries();
  result.latency_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  if (result.latency_ms > options.deadline_ms) {
    result.flags |= kDeadlineMiss;
    ++deadline_misses;
  }
}

Runtime::Runtime(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Runtime::~Runtime() = default;

Status Runtime::load(const std::string& bundle_dir, const RuntimeOptions& options,
                     std::unique_ptr<Runtime>* out) {
  if (!out) return {StatusCode::kInvalidArgument, "Runtime::load: out is null"};
  if (options.threads < 1 || options.threads > kMaxThreads) {
    return {StatusCode::kInvalidArgument, "RuntimeOptions::threads: expected an integer in [1, " +
                                              std::to_string(kMaxThreads) + "], found " +
                                              std::to_string(options.threads)};
  }
  if (!(options.deadline_ms > 0.0) || !std::isfinite(options.deadline_ms)) {
    return {StatusCode::kInvalidArgument,
            "RuntimeOptions::deadline_ms: expected a period > 0 ms, found " +
                std::to_string(options.deadline_ms)};
  }
  try {
    configure_threads(options.threads);
    if (options.tune_allocator) configure_allocator();
    auto impl = std::make_unique<Impl>();
    impl->options = options;
    impl->load(bundle_dir);
    out->reset(new Runtime(std::move(impl)));
    return {};
  } catch (const NotImplementedError& e) {
    return status_from_exception(e, StatusCode::kNotImplemented);
  } catch (const Error& e) {
    const std::string what = e.what();
    const bool missing =
        what.find("missing") != std::string::npos || what.find("no such") != std::string::npos;
    return status_from_exception(e, missing ? StatusCode::kNotFound : StatusCode::kCorrupt);
  } catch (const std::exception& e) {
    return status_from_exception(e, StatusCode::kCorrupt);
  }
}

Status Runtime::reset() {
  try {
    impl_->reset();
    return {};
  } catch (const std::exception& e) {
    return status_from_exception(e, StatusCode::kInternal);
  }
}

StepResult Runtime::make_result() const {
  StepResult r;
  r.action.assign(static_cast<size_t>(impl_->info.action_dim), 0.0f);
  r.channel_health.assign(static_cast<size_t>(impl_->info.tactile_channels), 0);
  return r;
}

namespace {

/// "" when a size the caller gave is the bundle's, else the message saying what differs.
std::string size_mismatch(const char* field, int64_t given, int64_t expected,
                          const std::vector<std::string>& names, const char* what) {
  if (given < 0 || given == expected) return "";
  return std::string("Runtime::step: ") + field + ": expected " + std::to_string(expected) +
         " values (the bundle's " + what + (names.empty() ? "" : ": " + names_text(names)) +
         "), found " + std::to_string(given);
}

}  // namespace

Status Runtime::step(const Observation& observation, StepResult* result) {
  const RuntimeInfo& info = impl_->info;
  if (!result || static_cast<int64_t>(result->action.size()) != info.action_dim ||
      static_cast<int64_t>(result->channel_health.size()) != info.tactile_channels) {
    return {StatusCode::kInvalidArgument,
            "Runtime::step: result must come from make_result() (action of " +
                std::to_string(info.action_dim) + " values, channel_health of " +
                std::to_string(info.tactile_channels) + ")"};
  }
  for (const std::string& mismatch :
       {size_mismatch("qpos", observation.num_joints, impl_->joints(), info.joint_names, "joints"),
        size_mismatch("nominal_action", observation.nominal_action_dim, info.action_dim,
                      info.action_names, "actions")}) {
    if (!mismatch.empty()) return {StatusCode::kInvalidArgument, mismatch};
  }
  if (!observation.qpos && impl_->joints() > 0) {
    return {StatusCode::kInvalidArgument, "Runtime::step: qpos is null; the bundle steps " +
                                              std::to_string(impl_->joints()) + " joints (" +
                                              names_text(info.joint_names) + ")"};
  }
  if (observation.tactile_samples < 0 ||
      (observation.tactile_samples > 0 && !observation.tactile)) {
    return {StatusCode::kInvalidArgument, "Runtime::step: tactile is null with " +
                                              std::to_string(observation.tactile_samples) +
                                              " samples"};
  }
  try {
    impl_->step(observation, *result);
    return {};
  } catch (const Error& e) {
    return status_from_exception(e, StatusCode::kInvalidArgument);
  } catch (const std::exception& e) {
    return status_from_exception(e, StatusCode::kInternal);
  }
}

const RuntimeInfo& Runtime::info() const {
  return impl_->info;
}
int64_t Runtime::deadline_misses() const {
  return impl_->deadline_misses;
}

}  // namespace craft::runtime
