#include "runtime/export.h"

#include <unistd.h>

#include <cstdio>
#include <filesystem>

#include "core/fs.h"
#include "datasets/episode.h"
#include "estimator/estimator_config.h"
#include "estimator/estimator_model.h"
#include "models/state_dict.h"
#include "runtime/bundle.h"
#include "runtime/mode_switch.h"
#include "runtime/recovery.h"
#include "sim/recovery.h"
#include "sim/unscrew_sim.h"
#include "train/run_folder.h"
#include "train/trainer.h"

namespace craft::runtime {

namespace {

namespace fs = std::filesystem;

double training_tactile_rate(const Json& run, const EstimatorConfig& config,
                             const std::string& run_dir) {
  if (config.signals.tactile_rate_hz > 0) return config.signals.tactile_rate_hz;
  const std::string data_dir = run.value("data_dir", std::string());
  if (data_dir.empty() || !fs::exists(data_dir)) {
    throw Error(run_dir +
                "/run.json: data_dir: expected the training data folder (to read its "
                "tactile rate), found '" +
                data_dir + "'; pass --tactile-rate-hz");
  }
  const EpisodeSummary first = inspect_episode(list_episode_files(data_dir).front());
  if (!(first.tactile_rate_hz > 0)) {
    throw Error(first.path +
                ": expected tactile data with a rate, found none; pass --tactile-rate-hz");
  }
  return first.tactile_rate_hz;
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

Json export_bundle(const ExportOptions& options) {
  if (options.out_dir.empty()) throw UsageError("--out: expected a bundle folder");
  if (fs::exists(options.out_dir) && !fs::is_empty(options.out_dir)) {
    throw Error(options.out_dir +
                ": expected a new or empty folder for the bundle, found one with files");
  }
  if (options.policy != "scripted") {
    throw NotImplementedError("craft export --policy " + options.policy +
                              " (learned policies in a bundle)");
  }
  const std::string& run_dir = options.estimator_run;
  const std::string config_path = run_file(run_dir, kRunConfigFile);
  if (!fs::exists(config_path)) {
    throw Error(run_dir + ": expected an estimator run folder (config.json), found none");
  }
  const Json run_config = load_json_file(config_path);
  const EstimatorConfig config = estimator_config_from_json(run_config, config_path);
  const Json run = load_json_file(run_file(run_dir, kRunInfoFile));
  const double rate_hz = options.tactile_rate_hz > 0 ? options.tactile_rate_hz
                                                     : training_tactile_rate(run, config, run_dir);
  const auto sample_shape =
      estimator_sample_shape(config.signals, rate_hz, estimator_input_for(config.model));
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

  const std::string action_names_source = "the simulator's ALOHA order";
  const auto& names = sim::UnscrewSim::action_names();
  const std::vector<std::string> joint_names(names.begin(), names.end());
  const std::string recovery_source =
      options.recovery_file.empty() ? sim::default_recovery_path() : options.recovery_file;
  load_recovery_trajectory(recovery_source, static_cast<int64_t>(joint_names.size()));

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

  TensorShapes shapes;
  for (const auto& [name, tensor] : weights) shapes[name] = tensor.sizes().vec();
  ModeSwitchConfig mode_switch;
  mode_switch.recovery_enabled = options.recovery_enabled;
  Json manifest = {{"models",
                    {{"estimator",
                      {{"type", config.model.type},
                       {"config", "estimator/config.json"},
                       {"weights", "estimator/weights.pt"},
                       {"checkpoint", checkpoint},
                       {"num_params", count_parameters(*net.module)},
                       {"input",
                        {{"name", config.model.uses_scalograms() ? "scalograms" : "bandpassed"},
                         {"shape", sample_shape}}},
                       {"output", {{"name", "logits"}, {"shape", {kNumAffordances}}}},
                       {"tensors", to_json(shapes)}}},
                     {"policy",
                      {{"type", "external"},
                       {"description",
                        "commands come from a controller outside the bundle (the simulator's "
                        "scripted expert in `craft rollout`); the runtime adds perception, "
                        "the mode switch and recovery"}}}}},
                   {"io",
                    {{"action_dim", joint_names.size()},
                     {"joint_names", joint_names},
                     {"joint_order", action_names_source},
                     {"control_rate_hz", kDefaultControlRateHz},
                     {"tactile_rate_hz", rate_hz},
                     {"tactile",
                      {{"name", "tactile"},
                       {"shape", {-1, kTactileSensors, kMagnetometersPerSensor}},
                       {"units", "uT (field magnitude)"}}},
                     {"classes", affordance_names()}}},
                   {"transform", signals::to_json(config.signals.resolved(rate_hz, config_path))},
                   {"filter", to_json(config.online)},
                   {"mode_switch", to_json(mode_switch)},
                   {"recovery", {{"file", "recovery.json"}, {"source", recovery_source}}},
                   {"source", {{"estimator_run", run_dir}, {"run", run}}}};
  write_manifest(temp.path, manifest,
                 {"estimator/config.json", "estimator/weights.pt", "recovery.json"});

  std::error_code ec;
  if (fs::exists(out)) fs::remove(out, ec);  // an empty folder, checked above
  fs::rename(temp.path, out, ec);
  if (ec) throw Error(options.out_dir + ": cannot move the bundle into place: " + ec.message());
  temp.keep = true;
  return verify_bundle(options.out_dir);
}

}  // namespace craft::runtime
