// craft eval --run RUN [--data DIR]: scores a trained run on its held-out episodes (split.json)
// and writes RUN/eval.json and RUN/confusion.png.

#include <iostream>

#include "cli.h"
#include "core/config.h"
#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "estimator/estimator_config.h"
#include "train/estimator_run.h"
#include "train/run_folder.h"

namespace craft::cli {

void register_eval(CLI::App& root, CommandTable& table) {
  struct Args {
    std::string run;
    std::string data;
    std::string test;
    bool no_online = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* app = root.add_subcommand(
      "eval", "Evaluate a trained run on its held-out episodes (writes eval.json, confusion.png)");
  app->add_option("--run", args->run, "a run folder written by craft train")->required();
  app->add_option("--data", args->data,
                  "dataset folder (default: the one the run trained on, from run.json)");
  app->add_option("--test", args->test,
                  "score every episode of this folder instead (a test set of the same skin and "
                  "robot); eval.json records the folder")
      ->excludes(app->get_option("--data"));
  app->add_flag("--no-online", args->no_online,
                "skip the online (EMA + duration filter) evaluation over every step");
  table.add(app, [args, &table]() {
    const std::string config_path = run_file(args->run, kRunConfigFile);
    if (!path_exists(config_path)) {
      throw Error(args->run + ": expected a run folder with config.json, found none");
    }
    const std::string kind = estimator::config_kind(load_json_file(config_path), config_path);
    if (kind == "policy") throw NotImplementedError("craft eval (run kind \"policy\")");
    train::EstimatorEvalOptions options;
    options.run_dir = args->run;
    options.data_dir = args->data;
    options.test_dir = args->test;
    options.online = !args->no_online;
    options.progress = !table.globals().quiet;
    const train::EstimatorEvaluation eval = train::evaluate_estimator_run(options);
    std::cout << train::confusion_table_text(eval.matrix, train::evaluation_title(eval));
    if (eval.online) {
      const estimator::OnlineMetrics& o = *eval.online;
      const auto value = [](const std::optional<double>& v) {
        return v ? number_text(*v) : std::string("n/a");
      };
      std::cout << "online: failure latency median " << value(o.latency_median_ms) << " ms, p95 "
                << value(o.latency_p95_ms) << " ms; false failure alarms " << o.false_failure_alarms
                << " (" << value(o.false_failure_alarms_per_min) << " /min, "
                << o.false_failure_alarms_success_episodes
                << " in success episodes); failure detection rate "
                << (o.failure_detection_rate ? percent_text(*o.failure_detection_rate) : "n/a")
                << "\n";
    }
    std::cout << "wrote " << run_file(args->run, "eval.json") << " and "
              << run_file(args->run, "confusion.png") << "\n";
    return 0;
  });
}

}  // namespace craft::cli
