// craft sweep --config FILE --data DIR --out DIR [--shard i/n] [--merge]: estimator variants x
// seeds on one split, summarised side by side (summary.json, summary.md).

#include <iostream>

#include "cli.h"
#include "core/error.h"
#include "train/sweep.h"

namespace craft::cli {

void register_sweep(CLI::App& root, CommandTable& table) {
  struct Args {
    std::string config;
    std::string data;
    std::string out;
    std::string shard = "0/1";
    bool merge = false;
    std::vector<std::string> set;
  };
  auto args = std::make_shared<Args>();
  CLI::App* app = root.add_subcommand(
      "sweep", "Train and evaluate estimator variants over seeds; summarise side by side");
  app->add_option("--config", args->config, "sweep config (configs/sweep_estimators.json)")
      ->required();
  app->add_option("--data", args->data, "dataset folder (not needed with --merge)");
  app->add_option("--out", args->out, "sweep folder: runs/<variant>-seed<s>/, cache/, summary.*")
      ->required();
  app->add_option("--shard", args->shard,
                  "run only runs whose index % n == i (e.g. a job array's task id)")
      ->capture_default_str();
  app->add_flag("--merge", args->merge, "only join finished runs into summary.json/summary.md");
  app->add_option("--set", args->set, "override a value of every run's config (after the sweep's)")
      ->take_all();
  table.add(app, [args, &table]() {
    const train::SweepConfig config = train::load_sweep_config(args->config);
    train::SweepOptions options;
    std::tie(options.shard_index, options.shard_count) = train::parse_shard(args->shard);
    options.run.data_dir = args->data;
    options.run.out_dir = args->out;
    options.run.progress = !table.globals().quiet;
    options.run.cli_threads = table.globals().threads;
    options.merge_only = args->merge;
    options.overrides = args->set;
    std::cout << to_json(train::run_sweep(config, options)).dump(2) << "\n";
    return 0;
  });
}

}  // namespace craft::cli
