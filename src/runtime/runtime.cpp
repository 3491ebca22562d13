// The robot runtime behind include/craft/runtime.h: the streaming tactile transform (the same
// code as training), the affordance estimator, the EMA + duration filter, the hierarchical
// mode switch, the recovery replay and, for learned-policy bundles, the ACT/CACT policy with its
// chunk queue or temporal ensemble. The one torch translation unit of the runtime.

#include "craft/runtime.h"

#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>

#include "core/compute.h"
#include "core/error.h"
#include "estimator/estimator_config.h"
#include "estimator/estimator_input.h"
#include "estimator/estimator_model.h"
#include "estimator/online_filter.h"
#include "models/state_dict.h"
#include "policy/act_policy.h"
#include "policy/policy_config.h"
#include "runtime/bundle.h"
#include "runtime/mode_switch.h"
#include "runtime/recovery.h"
#include "runtime/sensor_health.h"
#include "signals/tactile.h"

namespace craft::runtime {

namespace {

bool all_finite(const float* values, int64_t n) {
  for (int64_t i = 0; i < n; ++i) {
    if (!std::isfinite(values[i])) return false;
  }
  return true;
}

Status status_from_exception(const std::exception& e, StatusCode code) {
  return Status{code, e.what()};
}

TensorShapes shapes_of(const models::NamedTensors& tensors) {
  TensorShapes shapes;
  for (const auto& [name, tensor] : tensors) shapes[name] = tensor.sizes().vec();
  return shapes;
}

}  // namespace

struct Runtime::Impl {
  RuntimeInfo info;
  RuntimeOptions options;
  TactileGeometry geometry;
  EstimatorConfig estimator_config;
  EstimatorNet net;
  std::optional<signals::TactileStream> stream;
  signals::TactileStepOutput features;
  std::vector<int64_t> input_shape;  ///< [1, sample...]
  AffordanceFilter filter;
  ModeSwitch modes;
  RecoveryTrajectory recovery;
  RecoveryPlayer player;
  std::vector<float> last_action;
  bool has_last_action = false;
  int64_t deadline_misses = 0;
  std::array<float, kNumAffordances> probabilities{};
  bool have_probabilities = false;
  std::optional<policy::ActPolicy> policy;  ///< learned-policy bundles only
  int64_t complete_history_samples = 0;     ///< samples before the estimator's input is whole
  SensorHealthMonitor health;
  bool perception_stale = false;  ///< a sensor fault fed the history: restart it when healthy
  bool stopped = false;           ///< on_fault "stop" met a fault: hold until reset()

  void load(const std::string& dir);
  void reset();
  void step(const Observation& obs, StepResult& result);
  /// The tactile part of a step: sensor health, the transform, the estimator and the filter.
  /// Returns false while a sensor is unhealthy (the filter then holds its state).
  bool perceive(const Observation& obs, StepResult& result);
  /// Clears the tactile history, the estimate and the filter (z back to no-contact).
  void restart_perception();
  /// This step's command into result.action, by mode, faults and the policy.
  void command(const Observation& obs, const ModeTransition& transition, bool healthy, bool hold,
               StepResult& result);
  /// Runs the estimator on `features`; false when its output is not finite.
  bool estimate();
  void load_policy(const Json& entry, const std::string& dir);
  /// The learned policy's action for this step into `action`; false (and flags set) when it
  /// must hold instead.
  bool run_policy(const Observation& obs, float* action, uint32_t& flags);
};

void Runtime::Impl::load_policy(const Json& entry, const std::string& dir) {
  const std::string config_path = dir + "/" + entry.at("config").get<std::string>();
  const policy::PolicyRunConfig config =
      policy::policy_run_config_from_json(load_json_file(config_path), config_path);
  const models::ActOptions& model = config.model;
  if (model.action_dim != info.action_dim || model.qpos_dim != info.action_dim ||
      (model.qvel_dim != 0 && model.qvel_dim != info.action_dim)) {
    throw Error(config_path + ": model.action_dim/qpos_dim/qvel_dim: expected " +
                std::to_string(info.action_dim) + " (io.action_dim), found " +
                std::to_string(model.action_dim) + "/" + std::to_string(model.qpos_dim) + "/" +
                std::to_string(model.qvel_dim));
  }
  const int64_t images = estimator_config.signals.sa_images(geometry);
  if (model.sa_sensors != 0 && model.sa_sensors != images) {
    throw Error(config_path + ": model.sa_sensors: expected 0 or " + std::to_string(images) +
                " (the SA images of the bundle's skin, " + geometry.text() + "), found " +
                std::to_string(model.sa_sensors));
  }
  if (model.sa_sensors > 0 && (model.sa_height != estimator_config.signals.sa_height ||
                               model.sa_width != estimator_config.signals.sa_width)) {
    throw Error(config_path + ": model.sa_height/sa_width: expected the transform's " +
                std::to_string(estimator_config.signals.sa_height) + "x" +
                std::to_string(estimator_config.signals.sa_width) + ", found " +
                std::to_string(model.sa_height) + "x" + std::to_string(model.sa_width));
  }
  policy.emplace(model, config.policy, "cpu");
  const std::string weights_path = dir + "/" + entry.at("weights").get<std::string>();
  const models::NamedTensors weights = models::load_named_tensors(weights_path);
  check_tensor_shapes(tensor_shapes_from_json(entry.at("tensors"), "models.policy.tensors"),
                      shapes_of(weights), weights_path);
  models::load_module_state(*policy->module(), weights, weights_path);
  policy->module()->eval();
  policy->reset();
  info.cameras = model.cameras;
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
  const int64_t dim = info.action_dim;
  in.qpos = torch::from_blob(const_cast<float*>(obs.qpos), {dim}, torch::kFloat);
  if (model.qvel_dim > 0) {
    if (!obs.qvel) {
      flags |= kNonFiniteInput;
      return false;
    }
    in.qvel = torch::from_blob(const_cast<float*>(obs.qvel), {dim}, torch::kFloat);
  }
  if (model.sa_sensors > 0) {
    if (features.sa_images.data.empty()) {
      flags |= kTactileMissing;
      return false;
    }
    in.sa =
        torch::from_blob(features.sa_images.data.data(), features.sa_images.shape, torch::kFloat);
  }
  if (model.affordance_token) {
    // The confirmed z (after the EMA and duration filter) as one-hot, or the smoothed
    // probabilities; the policy config says which its training matched.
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
  if (!all_finite(a, dim)) {
    flags |= kNonFiniteOutput;
    return false;
  }
  std::copy(a, a + dim, action);
  return true;
}

void Runtime::Impl::load(const std::string& dir) {
  const Json manifest = verify_bundle(dir);
  const std::string manifest_path = dir + "/" + kManifestName;
  const Json backends = manifest.value("backends", Json{"libtorch"});  // older bundles: libtorch
  if (!backends.is_array()) {
    throw Error(manifest_path +
                ": backends: expected a list such as [\"libtorch\", \"onnx\"], found " +
                backends.dump());
  }
  if (std::find(backends.begin(), backends.end(), Json("libtorch")) == backends.end()) {
    throw NotImplementedError(manifest_path + ": backends " + backends.dump() +
                              ": this runtime runs the libtorch weights, which an ONNX-only "
                              "bundle lacks (export without --onnx-only); running its ONNX "
                              "models in the C++ runtime");
  }
  const Json& io = manifest.at("io");
  info.bundle_dir = dir;
  info.action_dim = io.at("action_dim").get<int64_t>();
  info.control_rate_hz = io.at("control_rate_hz").get<double>();
  info.tactile_rate_hz = io.at("tactile_rate_hz").get<double>();
  info.joint_names = io.at("joint_names").get<std::vector<std::string>>();
  info.class_names = io.at("classes").get<std::vector<std::string>>();
  geometry = bundle_tactile_geometry(io, manifest_path);
  info.tactile_sample_shape = geometry.sample_shape();
  info.tactile_sensor_names = geometry.names;
  if (static_cast<int64_t>(info.joint_names.size()) != info.action_dim) {
    throw Error(manifest_path + ": io.joint_names: expected " + std::to_string(info.action_dim) +
                " names (io.action_dim), found " + std::to_string(info.joint_names.size()));
  }

  const Json& policy = manifest.at("models").at("policy");
  info.policy = policy.at("type").get<std::string>();
  if (info.policy != "external" && info.policy != "act") {
    throw NotImplementedError(manifest_path + ": models.policy.type \"" + info.policy +
                              "\" in the runtime (known: external, act)");
  }

  const Json& estimator = manifest.at("models").at("estimator");
  const std::string config_path = dir + "/" + estimator.at("config").get<std::string>();
  estimator_config = estimator_config_from_json(load_json_file(config_path), config_path);
  info.estimator = enum_name(estimator_config.model.type);
  const auto sample_shape = estimator.at("input").at("shape").get<std::vector<int64_t>>();
  const auto expected_shape =
      estimator_sample_shape(estimator_config.signals, info.tactile_rate_hz, geometry,
                             estimator_input_for(estimator_config.model), config_path);
  if (expected_shape != sample_shape) {
    throw Error(manifest_path + ": models.estimator.input.shape: expected " +
                shape_string(expected_shape) + " (the transform at " +
                std::to_string(info.tactile_rate_hz) + " Hz), found " + shape_string(sample_shape));
  }
  net = make_estimator_net(estimator_config.model, sample_shape);
  const std::string weights_path = dir + "/" + estimator.at("weights").get<std::string>();
  const models::NamedTensors weights = models::load_named_tensors(weights_path);
  check_tensor_shapes(tensor_shapes_from_json(estimator.at("tensors"), "models.estimator.tensors"),
                      shapes_of(weights), weights_path);
  models::load_module_state(*net.module, weights, weights_path);
  net.module->eval();
  input_shape = {1};
  input_shape.insert(input_shape.end(), sample_shape.begin(), sample_shape.end());

  stream.emplace(estimator_config.signals, info.tactile_rate_hz, geometry);
  complete_history_samples =
      craft::complete_history_samples(estimator_config.signals, info.tactile_rate_hz);
  filter = AffordanceFilter(
      online_filter_config_from_json(JsonFields(manifest.at("filter"), "filter", manifest_path)));
  ModeSwitchConfig mode_config = parse_fields<ModeSwitchConfig>(
      JsonFields(manifest.at("mode_switch"), "mode_switch", manifest_path));
  mode_config.recovery_enabled = mode_config.recovery_enabled && options.recovery_enabled;
  modes = ModeSwitch(mode_config);
  recovery = load_recovery_trajectory(
      dir + "/" + manifest.at("recovery").at("file").get<std::string>(), info.action_dim);
  player = RecoveryPlayer(&recovery, info.action_dim);
  last_action.assign(static_cast<size_t>(info.action_dim), 0.0f);
  const SensorHealthConfig health_config = sensor_health_from_manifest(manifest, manifest_path);
  info.tactile_channels = geometry.values_per_sample();
  info.on_sensor_fault = enum_name(health_config.on_fault);
  health = SensorHealthMonitor(health_config, info.tactile_channels, info.tactile_rate_hz);
  if (info.policy == "act") load_policy(policy, dir);
}

void Runtime::Impl::restart_perception() {
  stream->reset();
  filter.reset();
  have_probabilities = false;
  probabilities = {};
}

void Runtime::Impl::reset() {
  restart_perception();
  modes.reset();
  health.reset();
  perception_stale = false;
  stopped = false;
  has_last_action = false;
  if (policy) policy->reset();
}

bool Runtime::Impl::estimate() {
  const NdArray<float>& x =
      net.input == EstimatorInput::kScalograms ? features.scalograms : features.bandpassed;
  c10::InferenceMode inference;
  const torch::Tensor probs = torch::softmax(
      net.forward(torch::from_blob(const_cast<float*>(x.data.data()), input_shape, torch::kFloat)),
      1);
  const float* p = probs.data_ptr<float>();
  if (!all_finite(p, kNumAffordances)) return false;
  for (int k = 0; k < kNumAffordances; ++k) probabilities[static_cast<size_t>(k)] = p[k];
  have_probabilities = true;
  return true;
}

bool Runtime::Impl::perceive(const Observation& obs, StepResult& result) {
  const int64_t n = obs.tactile_samples;
  const bool usable = n > 0 && all_finite(obs.tactile, n * info.tactile_channels);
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
    perception_stale = true;
    return false;
  }
  if (perception_stale) {
    restart_perception();
    perception_stale = false;
  }
  if (usable) {
    stream->push(obs.tactile, n);
    stream->outputs(features);
    // The estimator was trained on full histories only; a partial one (after reset or a
    // resume) is out of its distribution and reads as spurious failures.
    if (stream->samples_seen() < complete_history_samples) {
      result.flags |= kWarmingUp;
    } else if (!estimate()) {
      result.flags |= kNonFiniteOutput;
    }
  }
  if (have_probabilities && !(result.flags & (kTactileMissing | kNonFiniteOutput))) {
    filter.update(probabilities, obs.time_s);
  }
  return true;
}

void Runtime::Impl::command(const Observation& obs, const ModeTransition& transition, bool healthy,
                            bool hold, StepResult& result) {
  const int64_t dim = info.action_dim;
  float* action = result.action.data();
  if (stopped) {
    std::copy(last_action.begin(), last_action.end(), action);
    result.flags |= kSafeStop | kHeld;
    return;
  }
  if (transition.mode != Mode::kPolicy) {
    // The replay runs on even through bad inputs: it is the safe behaviour.
    player.next(action);
    return;
  }
  hold = hold || (!healthy && health.config().on_fault == FaultAction::kHold);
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
    std::copy(last_action.begin(), last_action.end(), action);
    result.flags |= kHeld;
  }
}

void Runtime::Impl::step(const Observation& obs, StepResult& result) {
  const auto start = std::chrono::steady_clock::now();
  const int64_t dim = info.action_dim;
  result.flags = 0;
  bool hold = false;
  if (!all_finite(obs.qpos, dim) || (obs.qvel && !all_finite(obs.qvel, dim)) ||
      (obs.nominal_action && !all_finite(obs.nominal_action, dim))) {
    result.flags |= kNonFiniteInput;
    hold = true;
  }
  const bool healthy = perceive(obs, result);
  if (!healthy && health.config().on_fault == FaultAction::kStop) stopped = true;
  const auto perceived = std::chrono::steady_clock::now();
  result.perception_ms = std::chrono::duration<double, std::milli>(perceived - start).count();
  result.policy_ms = 0.0;

  if (!has_last_action) {
    // Before any command exists, holding means holding where the robot is.
    if (!all_finite(obs.qpos, dim)) {
      throw Error("no finite qpos yet: there is no command to hold; check the joint encoders");
    }
    std::copy(obs.qpos, obs.qpos + dim, last_action.begin());
    has_last_action = true;
  }
  const ModeTransition transition = modes.update(filter.state(), player.done(), obs.torque_reset,
                                                 healthy && !health.suspect() && !stopped);
  if (transition.entered_recovery) player.start(last_action.data());
  if (transition.resumed) {
    restart_perception();
    if (policy) policy->reset();
  }
  command(obs, transition, healthy, hold, result);
  std::copy(result.action.begin(), result.action.end(), last_action.begin());

  result.mode = transition.mode;
  result.z_probabilities = probabilities;
  for (int k = 0; k < kNumAffordances; ++k) {
    result.z_smoothed[static_cast<size_t>(k)] =
        static_cast<float>(filter.smoothed()[static_cast<size_t>(k)]);
  }
  result.z = filter.state();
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

Status Runtime::step(const Observation& observation, StepResult* result) {
  if (!result || static_cast<int64_t>(result->action.size()) != impl_->info.action_dim ||
      static_cast<int64_t>(result->channel_health.size()) != impl_->info.tactile_channels) {
    return {StatusCode::kInvalidArgument,
            "Runtime::step: result must come from make_result() (action of " +
                std::to_string(impl_->info.action_dim) + " values, channel_health of " +
                std::to_string(impl_->info.tactile_channels) + ")"};
  }
  if (!observation.qpos) return {StatusCode::kInvalidArgument, "Runtime::step: qpos is null"};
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
