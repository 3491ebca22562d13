// craft info: the toolkit's build and compute environment, or (with --config) a model config's
// trainable parameters with a per-module breakdown.

#include <iostream>

#include "cli.h"
#include "core/compute.h"
#include "core/config.h"
#include "core/fs.h"
#include "core/torch_info.h"
#include "datasets/episode.h"
#include "datasets/policy_dataset.h"
#include "estimator/estimator_config.h"
#include "policy/policy_config.h"
#include "train/estimator_run.h"

namespace craft::cli {

namespace {

Json environment_report() {
  const BlasInfo blas = detect_blas();
  return {{"craft_version", CRAFT_VERSION},
          {"torch_version", torch_version()},
          {"blas",
           {{"name", blas.name}, {"library", blas.library_path}, {"reference", blas.reference}}},
          {"intra_op_threads", torch_num_threads()},
          {"hardware_threads", hardware_threads()},
          {"cuda_available", cuda_available()},
          {"default_device", resolve_device("auto")},
          {"data_dir", data_dir()}};
}

/// A policy config with what it leaves to the data (counts, cameras) taken from `data_dir`'s
/// episodes; as it is without one.
Json resolved_policy_config(Json config, const std::string& path, const std::string& data_dir) {
  if (data_dir.empty()) return config;
  const policy::PolicyRunConfig c = policy::policy_run_config_from_json(config, path);
  const std::vector<std::string> files = datasets::list_episode_files(data_dir);
  config["model"] = models::to_json(
      datasets::resolve_model_from_data(c.model, files, c.data, datasets::dataset_robot(files)));
  return config;
}

Json model_report(const std::string& path, const std::vector<std::string>& overrides,
                  const std::string& data_dir) {
  const Json config = load_config(path, overrides);
  const std::string kind = estimator::config_kind(config, path);
  if (kind == "estimator") return to_json(train::estimator_parameter_report(config, path));
  return to_json(policy::policy_parameter_report(resolved_policy_config(config, path, data_dir)));
}

}  // namespace

void register_info(CLI::App& root, CommandTable& table) {
  struct Args {
    std::string config;
    std::vector<std::string> overrides;
    std::string data;
  };
  auto args = std::make_shared<Args>();
  CLI::App* app = root.add_subcommand(
      "info", "Print the environment (BLAS, threads, device) or a model config's parameters");
  app->add_option("--config", args->config,
                  "a model config: print its trainable parameters per module as JSON");
  app->add_option("--set", args->overrides, "override a config key: a.b=value (repeatable)");
  app->add_option("--data", args->data,
                  "a dataset folder: the robot and skin a policy config leaves to the data "
                  "(qpos_dim -1, cameras [\"*\"], ...) come from its episodes");
  table.add(app, [args]() {
    const Json report = args->config.empty()
                            ? environment_report()
                            : model_report(args->config, args->overrides, args->data);
    std::cout << report.dump(2) << "\n";
    return 0;
  });
}

}  // namespace craft::cli
