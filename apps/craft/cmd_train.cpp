// craft train --config FILE --data DIR --out RUN [--set k=v ...] [--resume]: trains the model
// a config describes: an affordance estimator ("kind": "estimator") or a policy ("policy").

#include <iostream>

#include "cli.h"
#include "core/config.h"
#include "core/error.h"
#include "core/fs.h"
#include "estimator/estimator_config.h"
#include "train/estimator_run.h"
#include "train/policy_run.h"
#include "train/run_folder.h"

namespace craft::cli {

void register_train(CLI::App& root, CommandTable& table) {
  struct Args {
    std::string config;
    std::string data;
    std::string out;
    std::vector<std::string> set;
    bool resume = false;
    int64_t stop_after = 0;
    std::string init;
    bool init_partial = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* app = root.add_subcommand(
      "train", "Train an estimator (or a policy) from a config into a run folder");
  app->add_option("--config", args->config,
                  "run config (configs/estimator_cwt_cnn.json, ...); with --resume the run's "
                  "config.json is used when omitted");
  app->add_option("--data", args->data,
                  "dataset folder of episode files (with --resume: the run's when omitted)");
  app->add_option("--out", args->out, "run folder: must be new or empty unless --resume")
      ->required();
  app->add_option("--set", args->set, "override a config value, e.g. --set train.steps=200")
      ->take_all();
  app->add_flag("--resume", args->resume,
                "continue the interrupted run in --out from last.pt (model, optimizer, RNG)");
  app->add_option("--stop-after", args->stop_after,
                  "stop after this optimizer step (last.pt saved; continue with --resume); "
                  "0 = train to the end")
      ->capture_default_str();
  app->add_option("--init", args->init,
                  "policies: fine-tune from this run folder's last.pt (or this checkpoint "
                  "file); the model config must match, optimizer and schedule start afresh "
                  "(the config's init.from)");
  app->add_flag("--init-partial", args->init_partial,
                "with --init: copy only the tensors whose name and shape match the config's "
                "model (e.g. CACT(SA) to CACT(SA+RA)); run.json lists the fresh ones "
                "(init.partial)");
  table.add(app, [args, &table]() {
    if (args->config.empty() && !args->resume) {
      throw UsageError("--config: expected a config file (required without --resume)");
    }
    std::string source = args->config;
    Json config;
    if (!args->config.empty()) {
      config = load_config(args->config, args->set);
    } else if (!args->set.empty()) {
      source = run_file(args->out, kRunConfigFile);
      config = load_config(source, args->set);
    }
    const std::string kind = config.is_null()
                                 ? config_kind(load_json_file(run_file(args->out, kRunConfigFile)),
                                               run_file(args->out, kRunConfigFile))
                                 : config_kind(config, source);
    if (args->resume && (!args->init.empty() || args->init_partial)) {
      throw UsageError("--init: cannot be combined with --resume (the run's last.pt is used)");
    }
    TrainRunOptions options;
    options.data_dir = args->data;
    options.out_dir = args->out;
    options.resume = args->resume;
    options.progress = !table.globals().quiet;
    options.cli_threads = table.globals().threads;
    options.stop_at_step = args->stop_after;
    if (kind == "policy") {
      if (args->init_partial && args->init.empty() &&
          config.value("/init/from"_json_pointer, "").empty()) {
        throw UsageError(
            "--init-partial: expected --init (or init.from in the config), found none");
      }
      if (!args->init.empty()) config["init"]["from"] = args->init;
      if (args->init_partial) config["init"]["partial"] = true;
      std::cout << policy::to_json(policy::train_policy_run(config, source, options)).dump(2)
                << "\n";
      return 0;
    }
    if (kind != "estimator") {
      throw Error(source + ": kind: expected \"estimator\" or \"policy\", found \"" + kind + "\"");
    }
    if (!args->init.empty() || args->init_partial) {
      throw NotImplementedError("--init: fine-tuning an estimator");
    }
    std::cout << to_json(train_estimator_run(config, source, options)).dump(2) << "\n";
    return 0;
  });
}

}  // namespace craft::cli
