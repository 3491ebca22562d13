#include "export/export.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <set>

#include "core/fs.h"
#include "core/text.h"
#include "datasets/episode.h"
#include "estimator/estimator_config.h"
#include "estimator/estimator_model.h"
#include "export/onnx_export.h"
#include "models/state_dict.h"
#include "policy/act_policy.h"
#include "policy/policy_config.h"
#include "runtime/bundle.h"
#include "runtime/mode_switch.h"
#include "runtime/recovery.h"
#include "runtime/sensor_health.h"
#include "sim/recovery.h"
#include "sim/unscrew_sim.h"
#include "train/run_folder.h"
#include "train/trainer.h"

namespace craft::runtime {

const std::vector<std::string> kExportOverridableKeys = [] {
  std::vector<std::string> keys = {"online.ema_alpha",
                                   "online.duration_ms",
                                   "policy.n_action_steps",
                                   "policy.temporal_ensemble",
                                   "policy.temporal_ensemble_coeff",
                                   "policy.prefetch_steps",
                                   "policy.hold_first_query"};
  const Json health = to_json(SensorHealthConfig{});  // items() does not keep a temporary alive
  for (const auto& item : health.items()) {
    keys.push_back("sensor_health." + item.key());
  }
  return keys;
}();

namespace {

namespace fs = std::filesystem;

struct ExportOverrides {
  std::vector<std::string> estimator;
  std::vector<std::string> policy;
  std::vector<std::string> sensor_health;
};

ExportOverrides split_export_overrides(const std::vector<std::string>& overrides, bool learned) {
  ExportOverrides out;
  std::set<std::string> seen;
  for (const std::string& assignment : overrides) {
    const size_t eq = assignment.find('=');
    const std::string key = assignment.substr(0, eq);
    const auto& allowed = kExportOverridableKeys;
    if (eq == std::string::npos ||
        std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
      throw OptionError("overrides",
                        "expected key=value with key one of " + join(allowed) +
                            " (inference settings; the rest is fixed by training), found " +
                            (eq == std::string::npos ? "no '='" : "'" + key + "'"),
                        assignment);
    }
    if (!seen.insert(key).second) {
      throw OptionError("overrides", "expected each key once, found '" + key + "' twice",
                        assignment);
    }
    if (key.rfind("policy.", 0) == 0) {
      if (!learned) {
        throw OptionError("overrides",
                          "expected a learned policy for a policy setting, found policy "
                          "\"scripted\"",
                          assignment);
      }
      out.policy.push_back(assignment);
    } else if (key.rfind("sensor_health.", 0) == 0) {
      out.sensor_health.push_back(assignment);
    } else {
      out.estimator.push_back(assignment);
    }
  }
  return out;
}

/// Where a config's values came from, for validation errors: the file alone, or the file
/// changed by the overrides (so a bad override is not blamed on a file that does not hold it).
std::string config_source(const std::string& path, const std::vector<std::string>& overrides) {
  return overrides.empty() ? path : path + " with overrides " + join(overrides, ", ");
}

double training_tactile_rate(const Json& run, const EstimatorConfig& config,
                             const std::string& run_dir) {
  if (config.signals.tactile_rate_hz > 0) return config.signals.tactile_rate_hz;
  const std::string data_dir = run.value("data_dir", std::string());
  if (data_dir.empty() || !fs::exists(data_dir)) {
    throw OptionFailure("tactile_rate_hz",
                        "expected the robot's rate, since " + run_dir +
                            "/run.json's data_dir, which gives the training rate, is '" + data_dir +
                            "', not a folder");
  }
  const EpisodeSummary first = inspect_episode(list_episode_files(data_dir).front());
  if (!(first.tactile_rate_hz > 0)) {
    throw OptionFailure("tactile_rate_hz", "expected the robot's rate, since the training data (" +
                                               first.path + ") has no tactile rate");
  }
  return first.tactile_rate_hz;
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

struct PolicyExport {
  Json entry;
  Json config;
  models::NamedTensors weights;
  std::optional<OnnxModelRequest> onnx;  ///< the weights path is the bundle's, set later
  Json onnx_io;                          ///< policy_onnx_io
};

/// A policy trained on an estimator's filtered z learned that estimator's lag and errors; a
/// bundle with another estimator or filter feeds it a z it was not trained on. Not an error
/// (a user may mean it), but said.
void warn_on_affordance_mismatch(const policy::PolicyDataConfig& data, const std::string& run_dir,
                                 const std::string& estimator_run, const Json& bundle_filter) {
  const std::string run_path = run_file(run_dir, kRunInfoFile);
  if (!data.affordance_from_estimator() || !fs::exists(run_path)) return;
  const Json run = load_json_file(run_path);
  if (!run.contains("affordance")) return;
  const Json& trained = run.at("affordance");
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
        run_dir.c_str(), trained.value("estimator", std::string()).c_str(),
        trained_filter.dump().c_str(), estimator_run.c_str(), bundle_filter.dump().c_str());
  }
}

PolicyExport export_policy(const std::string& run_dir, const std::string& checkpoint_override,
                           const std::vector<std::string>& overrides,
                           const std::string& estimator_run, const EstimatorConfig& estimator,
                           double rate_hz, int64_t action_dim, bool onnx) {
  const std::string config_path = run_file(run_dir, kRunConfigFile);
  if (!fs::exists(config_path)) {
    throw Error(run_dir + ": expected a policy run folder (config.json) or \"scripted\", found " +
                (fs::exists(run_dir) ? "a folder without config.json" : "nothing"));
  }
  PolicyExport out;
  out.config = load_json_file(config_path);
  apply_overrides(out.config, overrides);
  const policy::PolicyRunConfig config =
      policy::policy_run_config_from_json(out.config, config_source(config_path, overrides));
  const models::ActOptions& model = config.model;
  if (model.action_dim != action_dim || model.qpos_dim != action_dim) {
    throw Error(config_path + ": model.action_dim/qpos_dim: expected " +
                std::to_string(action_dim) + " (the joints of the bundle), found " +
                std::to_string(model.action_dim) + "/" + std::to_string(model.qpos_dim));
  }
  if (model.sa_sensors > 0) {
    const auto policy_tactile = parse_fields<signals::TactileTransformConfig>(
        JsonFields(config.data.tactile, "data.tactile", config_path));
    check_sa_settings(policy_tactile.resolved(rate_hz, config_path),
                      estimator.signals.resolved(rate_hz), config_path);
  }
  policy::ActPolicyModule module(model);
  const std::string checkpoint =
      checkpoint_override.empty() ? run_file(run_dir, kRunBestCheckpoint) : checkpoint_override;
  load_checkpoint_weights(*module, checkpoint);
  out.weights = models::module_state(*module);
  if (onnx) {
    out.onnx = policy_onnx_request(module);
    out.onnx_io = policy_onnx_io(module, config);
  }
  TensorShapes shapes;
  for (const auto& [name, tensor] : out.weights) shapes[name] = tensor.sizes().vec();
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
    warn_on_affordance_mismatch(config.data, run_dir, estimator_run, to_json(estimator.online));
  }
  out.entry = {{"type", "act"},
               {"config", "policy/config.json"},
               {"weights", "policy/weights.pt"},
               {"checkpoint", checkpoint},
               {"num_params", count_parameters(*module)},
               {"cameras", model.cameras},
               {"inputs", inputs},
               {"output", {{"name", "action"}, {"shape", {model.action_dim}}}},
               {"chunk_size", model.chunk_size},
               {"temporal_ensemble", config.policy.temporal_ensemble},
               {"n_action_steps", config.policy.action_steps(model.chunk_size)},
               {"prefetch_steps", config.policy.prefetch_steps},
               {"hold_first_query", config.policy.hold_first_query},
               {"action_frame", enum_name(config.policy.action_frame)},
               {"tensors", to_json(shapes)},
               {"run", run_dir}};
  return out;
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

}  // namespace

namespace {

/// The config's two override sections, by name.
std::array<std::pair<const char*, const Json*>, 3> override_sections(const ExportConfig& c) {
  return {{{"online", &c.online}, {"policy", &c.policy}, {"sensor_health", &c.sensor_health}}};
}

/// The defaults with the sensor_health.* overrides, validated.
SensorHealthConfig sensor_health_config(const std::vector<std::string>& overrides) {
  Json json = {{"sensor_health", to_json(SensorHealthConfig{})}};
  apply_overrides(json, overrides);
  return parse_fields<SensorHealthConfig>(
      JsonFields(json.at("sensor_health"), "sensor_health", config_source("export", overrides)));
}

}  // namespace

void ExportConfig::validate(const std::string& source) const {
  if (kind != "export") config_value_error(source, "kind", "\"export\"", "\"" + kind + "\"");
  for (const auto& [section, values] : override_sections(*this)) {
    if (!values->is_object()) config_value_error(source, section, "an object", values->dump());
    for (const auto& item : values->items()) {
      const std::string name = std::string(section) + "." + item.key();
      const auto& allowed = kExportOverridableKeys;
      if (std::find(allowed.begin(), allowed.end(), name) == allowed.end()) {
        config_value_error(source, name, "one of " + join(allowed) + " (inference settings)",
                           "an unknown key" + did_you_mean(name, allowed));
      }
    }
  }
}

std::vector<std::string> ExportConfig::overrides() const {
  std::vector<std::string> out;
  for (const auto& [section, values] : override_sections(*this)) {
    for (const auto& item : values->items()) {
      out.push_back(std::string(section) + "." + item.key() + "=" + item.value().dump());
    }
  }
  return out;
}

ExportConfig load_export_config(const std::string& path) {
  return parse_fields<ExportConfig>(JsonFields(load_json_file(path), "", path));
}

ExportOptions with_export_config(ExportOptions options, const ExportConfig& config) {
  const auto key_of = [](const std::string& a) { return a.substr(0, a.find('=')); };
  std::vector<std::string> merged;
  for (const std::string& assignment : config.overrides()) {
    const bool replaced =
        std::any_of(options.overrides.begin(), options.overrides.end(),
                    [&](const std::string& o) { return key_of(o) == key_of(assignment); });
    if (!replaced) merged.push_back(assignment);
  }
  merged.insert(merged.end(), options.overrides.begin(), options.overrides.end());
  options.overrides = std::move(merged);
  options.recovery_enabled = options.recovery_enabled && config.recovery_enabled;
  return options;
}

namespace {

/// manifest.json before write_manifest adds the checksums.
Json bundle_manifest(const ExportOptions& options, const EstimatorConfig& config,
                     const std::string& config_path, const Json& run, const Json& policy_entry,
                     const models::NamedTensors& weights, int64_t num_params,
                     const std::string& checkpoint, const std::vector<int64_t>& sample_shape,
                     const TactileGeometry& geometry, double rate_hz,
                     const std::string& recovery_source) {
  std::vector<int64_t> tactile_shape = {-1};
  const std::vector<int64_t> sample = geometry.sample_shape();
  tactile_shape.insert(tactile_shape.end(), sample.begin(), sample.end());
  const std::string action_names_source = "the simulator's ALOHA order";
  const auto& names = sim::UnscrewSim::action_names();
  const std::vector<std::string> joint_names(names.begin(), names.end());
  TensorShapes shapes;
  for (const auto& [name, tensor] : weights) shapes[name] = tensor.sizes().vec();
  ModeSwitchConfig mode_switch;
  mode_switch.recovery_enabled = options.recovery_enabled;
  return {
      {"models",
       {{"estimator",
         {{"type", enum_name(config.model.type)},
          {"config", "estimator/config.json"},
          {"weights", "estimator/weights.pt"},
          {"checkpoint", checkpoint},
          {"num_params", num_params},
          {"input",
           {{"name", config.model.uses_scalograms() ? "scalograms" : "bandpassed"},
            {"shape", sample_shape}}},
          {"output", {{"name", "logits"}, {"shape", {kNumAffordances}}}},
          {"tensors", to_json(shapes)}}},
        {"policy", policy_entry}}},
      {"io",
       {{"action_dim", joint_names.size()},
        {"joint_names", joint_names},
        {"joint_order", action_names_source},
        {"control_rate_hz", kDefaultControlRateHz},
        {"tactile_rate_hz", rate_hz},
        {"tactile",
         {{"name", "tactile"},
          {"shape", tactile_shape},
          {"units", geometry.axes == 1 ? "uT (field magnitude)" : "uT (field vector x, y, z)"},
          {"geometry", write_fields(geometry)}}},
        {"classes", affordance_names()}}},
      {"transform", signals::to_json(config.signals.resolved(rate_hz, config_path))},
      {"filter", to_json(config.online)},
      {"mode_switch", to_json(mode_switch)},
      {"recovery", {{"file", "recovery.json"}, {"source", recovery_source}}},
      {"source",
       {{"estimator_run", options.estimator_run}, {"run", run}, {"overrides", options.overrides}}}};
}

/// The ONNX files into the manifest and the checksummed files; for an ONNX-only bundle, the
/// libtorch weights out of both (and off the disk), and the export's scratch folder removed.
void add_onnx_models(Json& manifest, std::vector<std::string>& files, const std::string& dir,
                     const std::vector<OnnxModelExport>& onnx, OnnxMode mode,
                     const Json& policy_io) {
  Json& models = manifest.at("models");
  for (const OnnxModelExport& m : onnx) {
    Json entry = to_json(m);
    if (m.name == "estimator") {
      entry["preprocessing"] = estimator_onnx_preprocessing();
    } else {
      // Beside each input's and output's name and shape, so a caller reads one entry per tensor.
      for (const char* side : {"inputs", "outputs"}) {
        for (Json& value : entry.at(side)) {
          const Json& io = policy_io.at(side);
          const std::string name = value.at("name").get<std::string>();
          if (io.contains(name)) value.update(io.at(name));
        }
      }
    }
    models.at(m.name)["onnx"] = entry;
    files.push_back(m.file);
  }
  fs::remove_all(dir + "/.onnx");
  if (mode != OnnxMode::kOnly) return;
  for (const char* name : {"estimator", "policy"}) {
    Json& entry = models.at(name);
    if (!entry.contains("weights")) continue;
    const std::string weights = entry.at("weights").get<std::string>();
    fs::remove(dir + "/" + weights);
    files.erase(std::remove(files.begin(), files.end(), weights), files.end());
    entry.erase("weights");
    entry.erase("tensors");
  }
}

/// The --onnx part of an export into the staged bundle `dir`: the ONNX files, their manifest
/// entries and checksummed names, and the manifest's "backends".
std::vector<OnnxModelExport> export_onnx(const std::string& dir, OnnxMode mode,
                                         const EstimatorModelConfig& model, EstimatorNet& net,
                                         const PolicyExport& policy, Json& manifest,
                                         std::vector<std::string>& files) {
  manifest["backends"] = mode == OnnxMode::kNone   ? Json{"libtorch"}
                         : mode == OnnxMode::kAlso ? Json{"libtorch", "onnx"}
                                                   : Json{"onnx"};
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

}  // namespace

Json to_json(const ExportResult& r) {
  return {{"bundle", r.bundle_dir},
          {"estimator", {{"type", r.estimator_type}, {"num_params", r.estimator_params}}},
          {"policy", r.policy_type},
          {"tactile_rate_hz", r.tactile_rate_hz},
          {"files", r.files},
          {"onnx", [&] {
             Json out = Json::array();
             for (const OnnxModelExport& m : r.onnx) out.push_back(to_json(m));
             return out;
           }()}};
}

ExportResult export_bundle(const ExportOptions& options) {
  if (options.out_dir.empty()) throw OptionError("out_dir", "expected a bundle folder");
  if (fs::exists(options.out_dir) && !fs::is_empty(options.out_dir)) {
    throw Error(options.out_dir +
                ": expected a new or empty folder for the bundle, found one with files");
  }
  const std::string& run_dir = options.estimator_run;
  const std::string config_path = run_file(run_dir, kRunConfigFile);
  if (!fs::exists(config_path)) {
    throw Error(run_dir + ": expected an estimator run folder (config.json), found none");
  }
  const bool learned = options.policy != "scripted";
  const ExportOverrides overrides = split_export_overrides(options.overrides, learned);
  const SensorHealthConfig sensor_health = sensor_health_config(overrides.sensor_health);
  Json run_config = load_json_file(config_path);
  apply_overrides(run_config, overrides.estimator);
  const EstimatorConfig config =
      estimator_config_from_json(run_config, config_source(config_path, overrides.estimator));
  const Json run = load_json_file(run_file(run_dir, kRunInfoFile));
  const double rate_hz = options.tactile_rate_hz > 0 ? options.tactile_rate_hz
                                                     : training_tactile_rate(run, config, run_dir);
  const TactileGeometry geometry = recorded_tactile_geometry(run_dir);
  const auto sample_shape = estimator_sample_shape(config.signals, rate_hz, geometry,
                                                   estimator_input_for(config.model), run_dir);
  const auto trained_shape = run.at("sample_shape").get<std::vector<int64_t>>();
  if (sample_shape != trained_shape) {
    throw Error(run_dir + ": the estimator was trained on inputs " + shape_string(trained_shape) +
                "; a sensor at " + std::to_string(rate_hz) + " Hz gives " +
                shape_string(sample_shape));
  }
  EstimatorNet net = make_estimator_net(config.model, sample_shape);
  const std::string checkpoint =
      options.checkpoint.empty() ? run_file(run_dir, kRunBestCheckpoint) : options.checkpoint;
  load_checkpoint_weights(*net.module, checkpoint);
  const models::NamedTensors weights = models::module_state(*net.module);

  const int64_t action_dim = static_cast<int64_t>(sim::UnscrewSim::action_names().size());
  const std::string recovery_source =
      options.recovery_file.empty() ? sim::default_recovery_path() : options.recovery_file;
  load_recovery_trajectory(recovery_source, action_dim);
  PolicyExport policy;
  if (learned) {
    policy = export_policy(options.policy, options.policy_checkpoint, overrides.policy, run_dir,
                           config, rate_hz, action_dim, options.onnx != OnnxMode::kNone);
  } else {
    policy.entry = {{"type", "external"},
                    {"description",
                     "commands come from a controller outside the bundle (the simulator's "
                     "scripted expert in `craft rollout`); the runtime adds perception, "
                     "the mode switch and recovery"}};
  }

  const fs::path out(options.out_dir);
  const fs::path parent = out.has_parent_path() ? out.parent_path() : fs::path(".");
  make_dirs(parent.string());
  TempFolder temp{
      (parent / ("." + out.filename().string() + ".tmp." + std::to_string(::getpid()))).string()};
  fs::remove_all(temp.path);
  make_dirs(temp.path + "/estimator");
  write_json_atomic(temp.path + "/estimator/config.json", run_config);
  models::save_named_tensors(temp.path + "/estimator/weights.pt", weights);
  fs::copy_file(recovery_source, temp.path + "/recovery.json");
  std::vector<std::string> files = {"estimator/config.json", "estimator/weights.pt",
                                    "recovery.json"};
  if (learned) {
    make_dirs(temp.path + "/policy");
    write_json_atomic(temp.path + "/policy/config.json", policy.config);
    models::save_named_tensors(temp.path + "/policy/weights.pt", policy.weights);
    files.push_back("policy/config.json");
    files.push_back("policy/weights.pt");
  }

  const int64_t num_params = count_parameters(*net.module);
  Json manifest =
      bundle_manifest(options, config, config_path, run, policy.entry, weights, num_params,
                      checkpoint, sample_shape, geometry, rate_hz, recovery_source);
  manifest["sensor_health"] = to_json(sensor_health);
  const std::vector<OnnxModelExport> onnx =
      export_onnx(temp.path, options.onnx, config.model, net, policy, manifest, files);
  write_manifest(temp.path, manifest, files);

  std::error_code ec;
  if (fs::exists(out)) fs::remove(out, ec);  // an empty folder, checked above
  fs::rename(temp.path, out, ec);
  if (ec) throw Error(options.out_dir + ": cannot move the bundle into place: " + ec.message());
  temp.keep = true;
  verify_bundle(options.out_dir);
  ExportResult result;
  result.bundle_dir = options.out_dir;
  result.estimator_type = enum_name(config.model.type);
  result.estimator_params = num_params;
  result.policy_type = learned ? "act" : "external";
  result.tactile_rate_hz = rate_hz;
  result.files = files;
  result.onnx = onnx;
  return result;
}

}  // namespace craft::runtime
