// craft eval --run RUN [--data DIR]: scores a trained run on its held-out episodes (split.json)
// and writes RUN/eval.json and RUN/confusion.png.

#include <iostream>

#include "cli.h"
#include "core/config.h"
#include "core/error.h"
#include "core/fs.h"
#include "estimator/estimator_config.h"
#include "train/estimator_run.h"
#include "train/run_folder.h"

namespace craft::cli {

void register_eval(CLI::App& root, CommandTable& table) {
  struct Args {
    std::string run;
    std::string data;
    bool no_online = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* app = root.add_subcommand(
      "eval", "Evaluate a trained run on its held-out episodes (writes eval.json, confusion.png)");
  app->add_option("--run", args->run, "a run folder written by craft train")->required();
  app->add_option("--data", args->data,
                  "dataset folder (default: the one the run trained on, from run.json)");
  app->add_flag("--no-online", args->no_online,
                "skip the online (EMA + duration filter) evaluation over every step");
  table.add(app, [args, &table]() {
    const std::string config_path = run_file(args->run, kRunConfigFile);
    if (!path_exists(config_path)) {
      throw Error(args->run + ": expected a run folder with config.json, found none");
    }
    const std::string kind = config_kind(load_json_file(config_path), config_path);
    if (kind == "policy") throw NotImplementedError("craft eval (run kind \"policy\")");
    EstimatorEvalOptions options;
    options.run_dir = args->run;
    options.data_dir = args->data;
    options.online = !args->no_online;
    options.progress = !table.globals().quiet;
    std::string text;
    const Json eval = evaluate_estimator_run(options, &text);
    std::cout << text;
    if (eval.contains("online")) {
      const Json& o = eval.at("online");
      std::cout << "online: failure latency median "
                << o.at("failure_latency_ms").at("median").dump() << " ms, p95 "
                << o.at("failure_latency_ms").at("p95").dump() << " ms; false failure alarms "
                << o.at("false_failure_alarms").dump() << " ("
                << o.at("false_failure_alarms_per_min").dump() << " /min, "
                << o.at("false_failure_alarms_success_episodes").dump()
                << " in success episodes); failure detection rate "
                << o.at("failure_detection_rate").dump() << "\n";
    }
    std::cout << "wrote " << run_file(args->run, "eval.json") << " and "
              << run_file(args->run, "confusion.png") << "\n";
    return 0;
  });
}

}  // namespace craft::cli
