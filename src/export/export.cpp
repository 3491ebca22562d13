#include "export/export.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>

#include "core/fs.h"
#include "core/text.h"
#include "datasets/episode.h"
#include "datasets/policy_dataset.h"
#include "domain/run_record.h"
#include "estimator/estimator_config.h"
#include "estimator/estimator_model.h"
#include "export/export_overrides.h"
#include "export/onnx_export.h"
#include "export/robot_limits.h"
#include "models/checkpoint.h"
#include "models/state_dict.h"
#include "policy/act_policy.h"
#include "policy/policy_config.h"
#include "runtime/bundle.h"
#include "runtime/manifest.h"
#include "runtime/recovery.h"
#include "runtime/sensor_health.h"

namespace craft::exporting {

namespace {

namespace fs = std::filesystem;

/// The episodes of the folder a run trained on; Error naming the run when it is gone.
std::vector<std::string> run_data_files(const RecordedRun& run, const std::string& needed_for) {
  const std::string& dir = run.data.data_dir;
  if (dir.empty() || !fs::exists(dir)) {
    throw OptionFailure("data_dir", "expected the training data, which gives " + needed_for +
                                        ", in " + run.path + "'s data_dir '" + dir +
                                        "', found no such folder");
  }
  return datasets::list_episode_files(dir);
}

/// The robot a run trained on: run.json's record, or for a run from before robots were data,
/// its data's episodes.
RobotDescription recorded_robot(const RecordedRun& run) {
  if (run.data.has_robot()) return run.data.robot;
  return datasets::dataset_robot(run_data_files(run, "the robot's joints and cameras"));
}

/// The tactile rate the bundle serves: the option, the estimator config's, run.json's record,
/// or the training data's first episode.
double bundle_tactile_rate(const ExportOptions& options, const estimator::EstimatorConfig& config,
                           const RecordedRun& run) {
  if (options.tactile_rate_hz > 0) return options.tactile_rate_hz;
  if (config.signals.tactile_rate_hz > 0) return config.signals.tactile_rate_hz;
  if (run.data.tactile_rate_hz > 0) return run.data.tactile_rate_hz;
  const datasets::EpisodeSummary first =
      datasets::inspect_episode(run_data_files(run, "the tactile rate").front());
  if (!(first.tactile_rate_hz > 0)) {
    throw OptionFailure("tactile_rate_hz", "expected the robot's rate, since the training data (" +
                                               first.path + ") has no tactile rate");
  }
  return first.tactile_rate_hz;
}

/// The control rate: run.json's record, or the training data's first episode.
double bundle_control_rate(const RecordedRun& run) {
  if (run.data.control_rate_hz > 0) return run.data.control_rate_hz;
  return datasets::inspect_episode(run_data_files(run, "the control rate").front()).control_rate_hz;
}

/// The SA images the runtime computes come from the estimator's transform; a policy trained on
/// other SA settings would see other images, so those settings must agree.
void check_sa_settings(const signals::TactileTransformConfig& policy,
                       const signals::TactileTransformConfig& estimator,
                       const std::string& policy_source) {
  const Json p = signals::to_json(policy);
  const Json e = signals::to_json(estimator);
  for (const char* key : {"sa_height", "sa_width", "sa_extent_mm", "sa_sigma_mm", "sa_layout_mm",
                          "sa_window_s", "baseline_window_s", "baseline_ut"}) {
    if (p.value(key, Json()) != e.value(key, Json())) {
      throw Error(policy_source + ": data.tactile." + key + ": expected the estimator's " +
                  e.value(key, Json()).dump() + " (the runtime computes one SA image for both), " +
                  "found " + p.value(key, Json()).dump());
    }
  }
}

/// A policy trained on an estimator's filtered z learned that estimator's lag and errors; a
/// bundle with another estimator or filter feeds it a z it was not trained on. Not an error
/// (a user may mean it), but said.
void warn_on_affordance_mismatch(const policy::PolicyDataConfig& data, const RecordedRun& run,
                                 const std::string& estimator_run, const Json& bundle_filter) {
  if (!data.affordance_from_estimator() || !run.json.contains("affordance")) return;
  const Json& trained = run.json.at("affordance");
  std::error_code ec;
  const bool same_run =
      fs::equivalent(trained.value("estimator", std::string()), estimator_run, ec) && !ec;
  const Json& trained_filter = trained.at("filter");
  bool same_filter = true;
  for (const char* key : {"ema_alpha", "duration_ms"}) {
    if (!trained_filter.contains(key) || !bundle_filter.contains(key) ||
        std::abs(trained_filter.at(key).get<double>() - bundle_filter.at(key).get<double>()) >
            1e-9) {
      same_filter = false;
    }
  }
  if (!same_run || !same_filter) {
    std::fprintf(
        stderr,
        "craft: warning: %s trained on z from %s with filter %s; this bundle feeds it "
        "z from %s with filter %s (match them with the estimator run and the online.* overrides)\n",
        run.dir.c_str(), trained.value("estimator", std::string()).c_str(),
        trained_filter.dump().c_str(), estimator_run.c_str(), bundle_filter.dump().c_str());
  }
}

struct PolicyExport {
  runtime::PolicyEntry entry;
  Json config;
  models::NamedTensors weights;
  std::optional<OnnxModelRequest> onnx;  ///< the weights path is the bundle's, set later
  Json onnx_io;                          ///< policy_onnx_io
};

/// The policy entry's "inputs": each camera with its crop and resize, qpos, qvel, SA, z.
Json policy_inputs(const models::ActOptions& model, const policy::PolicyRunConfig& config) {
  Json inputs = Json::array();
  for (int64_t c = 0; c < model.num_cameras(); ++c) {
    inputs.push_back({{"name", "images/" + model.cameras[static_cast<size_t>(c)]},
                      {"shape", {-1, -1, 3}},
                      {"crop", models::to_json(model.crop_of(c))},
                      {"resized_to", {model.image_height, model.image_width}}});
  }
  inputs.push_back({{"name", "qpos"}, {"shape", {model.qpos_dim}}});
  if (model.qvel_dim > 0) inputs.push_back({{"name", "qvel"}, {"shape", {model.qvel_dim}}});
  if (model.sa_sensors > 0) {
    inputs.push_back(
        {{"name", "sa"}, {"shape", {model.sa_sensors, model.sa_height, model.sa_width}}});
  }
  if (model.affordance_token) {
    inputs.push_back({{"name", "affordance"},
                      {"shape", {kNumAffordances}},
                      {"from", enum_name(config.policy.affordance_input)},
                      {"trained_on", enum_name(config.data.affordance_from)}});
  }
  return inputs;
}

PolicyExport export_policy(const RecordedRun& run, const RobotDescription& robot,
                           const std::string& checkpoint_override,
                           const std::vector<std::string>& overrides,
                           const std::string& estimator_run,
                           const estimator::EstimatorConfig& estimator, double rate_hz, bool onnx) {
  const std::string config_path = run_file(run.dir, kRunConfigFile);
  PolicyExport out;
  out.config = load_json_file(config_path);
  apply_overrides(out.config, overrides);
  const policy::PolicyRunConfig config =
      policy::policy_run_config_from_json(out.config, config_source(config_path, overrides));
  const models::ActOptions& model = config.model;
  datasets::check_policy_fits_robot(config, robot, run.dir);
  if (model.sa_sensors > 0) {
    const auto policy_tactile = parse_fields<signals::TactileTransformConfig>(
        JsonFields(config.data.tactile, "data.tactile", config_path));
    check_sa_settings(policy_tactile.resolved(rate_hz, config_path),
                      estimator.signals.resolved(rate_hz), config_path);
  }
  policy::ActPolicyModule module(model);
  const std::string checkpoint =
      checkpoint_override.empty() ? run_file(run.dir, kRunBestCheckpoint) : checkpoint_override;
  models::load_checkpoint_weights(*module, checkpoint);
  out.weights = models::module_state(*module);
  if (onnx) {
    out.onnx = policy_onnx_request(module);
    out.onnx_io = policy_onnx_io(module, config);
  }
  if (model.affordance_token) {
    warn_on_affordance_mismatch(config.data, run, estimator_run, to_json(estimator.online));
  }
  runtime::PolicyEntry& e = out.entry;
  e.type = "act";
  e.config = "policy/config.json";
  e.weights = "policy/weights.pt";
  e.checkpoint = checkpoint;
  e.num_params = models::count_parameters(*module);
  e.cameras = model.cameras;
  e.inputs = policy_inputs(model, config);
  e.output = {"action", {model.action_dim}};
  e.chunk_size = model.chunk_size;
  e.temporal_ensemble = config.policy.temporal_ensemble;
  e.n_action_steps = config.policy.action_steps(model.chunk_size);
  e.prefetch_steps = config.policy.prefetch_steps;
  e.hold_first_query = config.policy.hold_first_query;
  e.action_frame = enum_name(config.policy.action_frame);
  e.tensors = models::tensor_shapes(out.weights);
  e.run = run.dir;
  return out;
}

/// The bundle's recovery, and the trajectory to copy into it (none for an external one).
struct RecoveryChoice {
  runtime::RecoveryEntry entry;
  std::optional<runtime::RecoveryTrajectory> trajectory;
  std::string note;  ///< why the recovery is external when nobody asked for it
};

RecoveryChoice load_recovery(const std::string& path, const RobotDescription& robot,
                             double control_rate_hz) {
  RecoveryChoice choice;
  choice.trajectory = runtime::load_recovery_trajectory(path);
  runtime::recovery_action_indices(*choice.trajectory, robot.action_names, path);
  if (std::abs(choice.trajectory->control_rate_hz - control_rate_hz) > 1e-9 * control_rate_hz) {
    throw Error(path + ": control_rate_hz: expected the bundle's control rate " +
                number_text(control_rate_hz) + " Hz (one waypoint per control step), found " +
                number_text(choice.trajectory->control_rate_hz) + " Hz");
  }
  choice.entry = {runtime::RecoveryKind::kTrajectory, "recovery.json", path};
  return choice;
}

RecoveryChoice choose_recovery(const ExportOptions& options, const RobotDescription& robot,
                               const std::string& data_dir, double control_rate_hz) {
  const std::string& file = options.recovery_file;
  if (file == kExternalRecovery)
    return {{runtime::RecoveryKind::kExternal, "", "requested"}, {}, ""};
  if (options.perception_only) {
    if (!file.empty()) {
      throw OptionError(
          "recovery_file",
          "expected none or \"external\" for a bundle without joints, found '" + file + "'");
    }
    return {{runtime::RecoveryKind::kExternal, "", "a bundle without joints"}, {}, ""};
  }
  if (!file.empty()) return load_recovery(file, robot, control_rate_hz);
  const std::string in_data = data_dir.empty() ? "" : data_dir + "/" + kDatasetRecoveryFile;
  if (!in_data.empty() && fs::exists(in_data)) {
    return load_recovery(in_data, robot, control_rate_hz);
  }
  RecoveryChoice choice{{runtime::RecoveryKind::kExternal, "", "none given"}, {}, ""};
  choice.note = "no recovery trajectory given (--recovery FILE, or " +
                std::string(kDatasetRecoveryFile) + " in the data folder " + data_dir +
                "): the recovery is external (your controller runs its own when the mode says "
                "recovery; `craft recovery` cuts a trajectory from an episode)";
  return choice;
}

/// The limits of the robot file, of the data, or none (disabled, or no action entries).
runtime::SafetyConfig bundle_safety(const ExportOptions& options, const SafetySettings& settings,
                                    const RobotDescription& robot, const RecordedRun& run,
                                    const RecoveryChoice& recovery) {
  runtime::SafetyConfig safety;
  safety.enabled = settings.enabled && robot.action_dim() > 0;
  safety.on_violation = settings.on_violation;
  if (!safety.enabled) return safety;
  if (!options.robot_file.empty()) {
    safety.source = options.robot_file;
    safety.joints =
        limits_from_file(load_robot_limits_file(options.robot_file), options.robot_file, robot);
  } else {
    // What the commands did, as run.json records it (a run from before: read from the data).
    safety.source = "data";
    const std::vector<CommandRange> ranges =
        !run.data.command_ranges.empty()
            ? run.data.command_ranges
            : datasets::dataset_command_ranges(
                  run_data_files(run, "the default safety limits (or give --robot FILE)"));
    const runtime::RecoveryTrajectory* trajectory =
        recovery.trajectory ? &*recovery.trajectory : nullptr;
    safety.joints = limits_from_ranges(ranges, robot, trajectory, settings, run.data.data_dir);
  }
  return safety;
}

/// A validated struct from the defaults and `--set` overrides of one section.
template <class C>
C section_config(const char* section, const std::vector<std::string>& overrides) {
  Json json = {{section, to_json(C{})}};
  apply_overrides(json, overrides);
  return parse_fields<C>(JsonFields(json.at(section), section, config_source("export", overrides)));
}

/// Removes a half-written bundle folder unless committed.
struct TempFolder {
  std::string path;
  bool keep = false;
  ~TempFolder() {
    std::error_code ec;
    if (!keep) fs::remove_all(path, ec);
  }
};

/// The ONNX files into the manifest and the checksummed files; for an ONNX-only bundle, the
/// libtorch weights out of both (and off the disk), and the export's scratch folder removed.
void add_onnx_models(runtime::BundleManifest& manifest, std::vector<std::string>& files,
                     const std::string& dir, const std::vector<OnnxModelExport>& onnx,
                     OnnxMode mode, const Json& policy_io) {
  for (const OnnxModelExport& m : onnx) {
    Json entry = to_json(m);
    if (m.name == "estimator") {
      entry["preprocessing"] = estimator_onnx_preprocessing();
      manifest.models.estimator.onnx = entry;
      files.push_back(m.file);
      continue;
    }
    // Beside each input's and output's name and shape, so a caller reads one entry per tensor.
    for (const char* side : {"inputs", "outputs"}) {
      for (Json& value : entry.at(side)) {
        const Json& io = policy_io.at(side);
        const std::string name = value.at("name").get<std::string>();
        if (io.contains(name)) value.update(io.at(name));
      }
    }
    manifest.models.policy.onnx = entry;
    files.push_back(m.file);
  }
  fs::remove_all(dir + "/.onnx");
  if (mode != OnnxMode::kOnly) return;
  for (std::string* weights :
       {&manifest.models.estimator.weights, &manifest.models.policy.weights}) {
    if (weights->empty()) continue;
    fs::remove(dir + "/" + *weights);
    files.erase(std::remove(files.begin(), files.end(), *weights), files.end());
    weights->clear();
  }
  manifest.models.estimator.tensors.clear();
  manifest.models.policy.tensors.clear();
}

/// The --onnx part of an export into the staged bundle `dir`: the ONNX files, their manifest
/// entries and checksummed names, and the manifest's "backends".
std::vector<OnnxModelExport> export_onnx(const std::string& dir, OnnxMode mode,
                                         const estimator::EstimatorModelConfig& model,
                                         estimator::EstimatorNet& net, const PolicyExport& policy,
                                         runtime::BundleManifest& manifest,
                                         std::vector<std::string>& files) {
  manifest.backends = mode == OnnxMode::kNone   ? std::vector<std::string>{"libtorch"}
                      : mode == OnnxMode::kAlso ? std::vector<std::string>{"libtorch", "onnx"}
                                                : std::vector<std::string>{"onnx"};
  if (mode == OnnxMode::kNone) return {};
  std::vector<OnnxModelRequest> requests = {
      estimator_onnx_request(model, net, dir + "/estimator/weights.pt")};
  if (policy.onnx) {
    requests.push_back(*policy.onnx);
    requests.back().weights = dir + "/policy/weights.pt";
  }
  std::vector<OnnxModelExport> onnx = export_onnx_models(requests, dir, dir + "/.onnx");
  add_onnx_models(manifest, files, dir, onnx, mode, policy.onnx_io);
  return onnx;
}

/// What the export reads from the estimator run, once.
struct EstimatorExport {
  RecordedRun run;
  Json config_json;  ///< the run's config with the online.* overrides
  estimator::EstimatorConfig config;
  double rate_hz = 0.0;
  std::vector<int64_t> sample_shape;
  std::string checkpoint;
};

EstimatorExport read_estimator(const ExportOptions& options, const ExportOverrides& overrides) {
  const std::string& run_dir = options.estimator_run;
  const std::string config_path = run_file(run_dir, kRunConfigFile);
  if (!fs::exists(config_path)) {
    throw Error(run_dir + ": expected an estimator run folder (config.json), found none");
  }
  EstimatorExport e;
  e.run = read_recorded_run(run_dir);
  e.config_json = load_json_file(config_path);
  apply_overrides(e.config_json, overrides.estimator);
  e.config = estimator::estimator_config_from_json(e.config_json,
                                                   config_source(config_path, overrides.estimator));
  e.rate_hz = bundle_tactile_rate(options, e.config, e.run);
  const TactileGeometry& geometry = e.run.data.tactile_geometry;
  e.sample_shape =
      estimator::estimator_sample_shape(e.config.signals, e.rate_hz, geometry,
                                        estimator::estimator_input_for(e.config.model), run_dir);
  if (e.sample_shape != e.run.data.sample_shape) {
    throw Error(run_dir + ": the estimator was trained on inputs " +
                shape_string(e.run.data.sample_shape) + "; a sensor at " + number_text(e.rate_hz) +
                " Hz gives " + shape_string(e.sample_shape));
  }
  e.checkpoint =
      options.checkpoint.empty() ? run_file(run_dir, kRunBestCheckpoint) : options.checkpoint;
  return e;
}

runtime::EstimatorEntry estimator_entry(const EstimatorExport& e,
                                        const models::NamedTensors& weights, int64_t num_params) {
  runtime::EstimatorEntry entry;
  entry.type = enum_name(e.config.model.type);
  entry.config = "estimator/config.json";
  entry.weights = "estimator/weights.pt";
  entry.checkpoint = e.checkpoint;
  entry.num_params = num_params;
  entry.input = {e.config.model.uses_scalograms() ? "scalograms" : "bandpassed", e.sample_shape};
  entry.output = {"logits", {kNumAffordances}};
  entry.tensors = models::tensor_shapes(weights);
  return entry;
}

runtime::BundleIo bundle_io(const EstimatorExport& e, const RobotDescription& robot,
                            double control_rate_hz) {
  runtime::BundleIo io;
  io.robot = robot;
  io.control_rate_hz = control_rate_hz;
  io.tactile_rate_hz = e.rate_hz;
  const TactileGeometry& geometry = e.run.data.tactile_geometry;
  io.tactile.shape = {-1};
  const std::vector<int64_t> sample = geometry.sample_shape();
  io.tactile.shape.insert(io.tactile.shape.end(), sample.begin(), sample.end());
  io.tactile.units = geometry.axes == 1 ? "uT (field magnitude)" : "uT (field vector x, y, z)";
  io.tactile.geometry = geometry;
  return io;
}

/// The robot the bundle serves: the policy run's, else the estimator run's data's; none for a
/// perception-only bundle.
RobotDescription bundle_robot(const ExportOptions& options, const EstimatorExport& estimator,
                              const std::optional<RecordedRun>& policy_run) {
  if (options.perception_only) return {};
  return recorded_robot(policy_run ? *policy_run : estimator.run);
}

/// A fresh staging folder beside the output: ".<name>.tmp.<pid>".
std::string staging_path(const std::string& out_dir) {
  const fs::path out(out_dir);
  const fs::path parent = out.has_parent_path() ? out.parent_path() : fs::path(".");
  make_dirs(parent.string());
  const fs::path path =
      parent / ("." + out.filename().string() + ".tmp." + std::to_string(::getpid()));
  fs::remove_all(path);
  return path.string();
}

void check_out_dir(const ExportOptions& options) {
  if (options.out_dir.empty()) throw OptionError("out_dir", "expected a bundle folder");
  if (fs::exists(options.out_dir) && !fs::is_empty(options.out_dir)) {
    throw Error(options.out_dir +
                ": expected a new or empty folder for the bundle, found one with files");
  }
  if (options.perception_only && options.policy != "scripted") {
    throw OptionError("perception_only",
                      "expected policy \"scripted\" (an external controller) for a bundle "
                      "without joints, found '" +
                          options.policy + "'");
  }
}

}  // namespace

Json to_json(const ExportResult& r) {
  return {{"bundle", r.bundle_dir},
          {"estimator", {{"type", r.estimator_type}, {"num_params", r.estimator_params}}},
          {"policy", r.policy_type},
          {"tactile_rate_hz", r.tactile_rate_hz},
          {"robot", write_fields(r.robot)},
          {"recovery", r.recovery},
          {"safety_source", r.safety_source},
          {"files", r.files},
          {"onnx", [&] {
             Json out = Json::array();
             for (const OnnxModelExport& m : r.onnx) out.push_back(to_json(m));
             return out;
           }()}};
}

ExportResult export_bundle(const ExportOptions& options) {
  check_out_dir(options);
  const bool learned = options.policy != "scripted";
  const ExportOverrides overrides = split_export_overrides(options.overrides, learned);
  const auto sensor_health =
      section_config<runtime::SensorHealthConfig>("sensor_health", overrides.sensor_health);
  const auto safety_settings = section_config<SafetySettings>("safety", overrides.safety);
  const EstimatorExport estimator = read_estimator(options, overrides);
  estimator::EstimatorNet net =
      estimator::make_estimator_net(estimator.config.model, estimator.sample_shape);
  models::load_checkpoint_weights(*net.module, estimator.checkpoint);
  const models::NamedTensors weights = models::module_state(*net.module);

  std::optional<RecordedRun> policy_run;
  if (learned) {
    if (!fs::exists(run_file(options.policy, kRunConfigFile))) {
      throw OptionFailure(
          "policy",
          "expected a policy run folder (config.json, run.json) or "
          "\"scripted\", found " +
              (fs::exists(options.policy) ? "'" + options.policy + "' without config.json"
                                          : "no '" + options.policy + "'"));
    }
    policy_run = read_recorded_run(options.policy);
  }
  const RecordedRun& robot_run = policy_run ? *policy_run : estimator.run;
  const RobotDescription robot = bundle_robot(options, estimator, policy_run);
  const double control_rate_hz = bundle_control_rate(robot_run);
  const RecoveryChoice recovery =
      choose_recovery(options, robot, robot_run.data.data_dir, control_rate_hz);
  PolicyExport policy;
  if (learned) {
    policy = export_policy(*policy_run, robot, options.policy_checkpoint, overrides.policy,
                           options.estimator_run, estimator.config, estimator.rate_hz,
                           options.onnx != OnnxMode::kNone);
  } else {
    policy.entry.description =
        "commands come from a controller outside the bundle; the runtime adds perception, the "
        "mode switch, recovery and the safety limits";
  }

  runtime::BundleManifest manifest;
  manifest.models.estimator =
      estimator_entry(estimator, weights, models::count_parameters(*net.module));
  manifest.models.policy = policy.entry;
  manifest.io = bundle_io(estimator, robot, control_rate_hz);
  manifest.transform = estimator.config.signals.resolved(estimator.rate_hz, options.estimator_run);
  manifest.filter = estimator.config.online;
  manifest.mode_switch.recovery_enabled = options.recovery_enabled;
  manifest.recovery = recovery.entry;
  manifest.sensor_health = sensor_health;
  manifest.safety = bundle_safety(options, safety_settings, robot, robot_run, recovery);
  manifest.source = {options.estimator_run, learned ? options.policy : "", estimator.run.json,
                     options.overrides};
  manifest.validate("the bundle for " + options.out_dir);

  TempFolder temp{staging_path(options.out_dir)};
  make_dirs(temp.path + "/estimator");
  write_json_atomic(temp.path + "/estimator/config.json", estimator.config_json);
  models::save_named_tensors(temp.path + "/estimator/weights.pt", weights);
  std::vector<std::string> files = {"estimator/config.json", "estimator/weights.pt"};
  if (recovery.trajectory) {
    runtime::save_recovery_trajectory(temp.path + "/" + recovery.entry.file, *recovery.trajectory);
    files.push_back(recovery.entry.file);
  }
  if (learned) {
    make_dirs(temp.path + "/policy");
    write_json_atomic(temp.path + "/policy/config.json", policy.config);
    models::save_named_tensors(temp.path + "/policy/weights.pt", policy.weights);
    files.push_back("policy/config.json");
    files.push_back("policy/weights.pt");
  }
  const std::vector<OnnxModelExport> onnx =
      export_onnx(temp.path, options.onnx, estimator.config.model, net, policy, manifest, files);
  runtime::write_manifest(temp.path, manifest, files);

  std::error_code ec;
  if (fs::exists(options.out_dir)) fs::remove(options.out_dir, ec);  // an empty folder
  fs::rename(temp.path, options.out_dir, ec);
  if (ec) throw Error(options.out_dir + ": cannot move the bundle into place: " + ec.message());
  temp.keep = true;
  runtime::read_manifest(options.out_dir);
  ExportResult result;
  result.bundle_dir = options.out_dir;
  result.estimator_type = manifest.models.estimator.type;
  result.estimator_params = manifest.models.estimator.num_params;
  result.policy_type = learned ? "act" : "external";
  result.tactile_rate_hz = estimator.rate_hz;
  result.robot = robot;
  result.recovery = enum_name(recovery.entry.type);
  result.recovery_note = recovery.note;
  result.safety_source = manifest.safety.enabled ? manifest.safety.source : "";
  result.files = files;
  result.onnx = onnx;
  return result;
}

}  // namespace craft::exporting
