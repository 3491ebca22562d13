#include "demo/demo.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "core/compute.h"
#include "core/fs.h"
#include "core/text.h"
#include "datasets/episode.h"
#include "datasets/inspect_report.h"
#include "export/export.h"
#include "rollout/closed_loop.h"
#include "sim/generate.h"
#include "sim/sim_config.h"
#include "train/estimator_run.h"
#include "viz/transform_render.h"

namespace craft {

namespace {

namespace fs = std::filesystem;

class Stage {
 public:
  Stage(int index, int count, const std::string& title) : start_(std::chrono::steady_clock::now()) {
    std::printf("\n[%d/%d] %s\n", index, count, title.c_str());
    std::fflush(stdout);
  }
  double elapsed_s() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_;
};

std::string percent(double fraction) {
  char buffer[16];
  std::snprintf(buffer, sizeof buffer, "%.1f%%", 100.0 * fraction);
  return buffer;
}

Json train_and_evaluate(const std::string& model, const DemoOptions& options,
                        const std::string& data_dir, const std::string& run_dir) {
  const std::string config_path = data_path("configs/estimator_" + model + ".json");
  const Json config = load_config(
      config_path,
      {"train.epochs=" + std::to_string(options.estimator_epochs),
       "data.windows_per_class=" + std::to_string(options.windows_per_class),
       "data.seed=" + std::to_string(options.seed), "train.seed=" + std::to_string(options.seed)});
  EstimatorTrainOptions train;
  train.data_dir = data_dir;
  train.out_dir = run_dir;
  train.progress = options.progress;
  const Json run = train_estimator_run(config, config_path, train);
  EstimatorEvalOptions eval;
  eval.run_dir = run_dir;
  eval.progress = options.progress;
  std::string table;
  Json result = evaluate_estimator_run(eval, &table);
  std::printf("%s (%s params): accuracy %s, failure recall %s\n%s", model.c_str(),
              result.value("num_params", Json()).dump().c_str(),
              percent(result.value("accuracy", 0.0)).c_str(),
              percent(result["recall"].value("failure", 0.0)).c_str(), table.c_str());
  result["run"] = run;
  return result;
}

void print_table1(const Json& cnn, const Json& mlp) {
  std::printf("\nTable 1 (held-out steps, episode-wise split):\n");
  std::printf("  %-10s %10s %10s %16s %17s\n", "model", "params", "accuracy", "failure recall",
              "failure precision");
  for (const auto* r : {&mlp, &cnn}) {
    std::printf("  %-10s %10s %10s %16s %17s\n", r->value("model", "?").c_str(),
                r->value("num_params", Json()).dump().c_str(),
                percent(r->value("accuracy", 0.0)).c_str(),
                percent((*r)["recall"].value("failure", 0.0)).c_str(),
                percent((*r)["precision"].value("failure", 0.0)).c_str());
  }
  std::printf("  (paper: seq-MLP 74.4%%, CWT+CNN 94.9%% accuracy, 96.2%% failure recall)\n");
}

}  // namespace

Json run_demo(const DemoOptions& options) {
  if (options.episodes < 10) {
    throw UsageError(
        "--episodes: expected >= 10 (5 per torque setting, so that the 8:2 split holds out one "
        "of each), found " +
        std::to_string(options.episodes));
  }
  if (fs::exists(options.out_dir) && !fs::is_empty(options.out_dir)) {
    throw Error(options.out_dir +
                ": expected a new or empty folder for the demo, found one "
                "with files (pass --out to pick another)");
  }
  make_dirs(options.out_dir);
  const auto demo_start = std::chrono::steady_clock::now();
  const int workers = options.workers > 0 ? options.workers : hardware_threads();
  const std::string data_dir = options.out_dir + "/data";
  const std::string pictures_dir = options.out_dir + "/pictures";
  constexpr int kStages = 6;
  Json summary = {{"out_dir", options.out_dir}, {"seed", options.seed}};
  std::vector<std::string> pictures;

  {
    Stage stage(1, kStages, "Generate scripted demonstrations in the MuJoCo simulator");
    sim::SimConfig config = sim::load_sim_config(data_path("configs/sim_unscrew.json"));
    config.render = false;
    sim::GenerateOptions generate;
    generate.out_dir = data_dir;
    generate.episodes = options.episodes;
    generate.seed = options.seed;
    generate.workers = workers;
    generate.progress = options.progress;
    generate.config_source = "configs/sim_unscrew.json (render off)";
    const sim::GenerateSummary g = sim::generate_dataset(config, generate);
    std::vector<EpisodeSummary> episodes;
    for (const auto& file : list_episode_files(data_dir)) episodes.push_back(inspect_episode(file));
    std::cout << dataset_report_text(summarize_dataset(data_dir, episodes));
    std::printf("  %lld episodes, %.0f s simulated in %s (%.1fx real time)\n",
                static_cast<long long>(g.records.size()), g.simulated_s,
                format_duration(g.wall_s).c_str(), g.wall_s > 0 ? g.simulated_s / g.wall_s : 0.0);
    summary["dataset"] = {{"dir", data_dir},
                          {"episodes", g.records.size()},
                          {"simulated_s", g.simulated_s},
                          {"wall_s", g.wall_s}};
  }
  {
    Stage stage(2, kStages, "Mechanoreceptor transform of a failure episode (SA, RA1, RA2)");
    const auto files = list_episode_files(data_dir);
    std::string failure_file = files.back();
    for (const auto& file : files) {
      if (inspect_episode(file).torque_condition == "insufficient") {
        failure_file = file;
        break;
      }
    }
    const Episode episode = read_episode(failure_file);
    const Json estimator = load_json_file(data_path("configs/estimator_cwt_cnn.json"));
    const signals::TactileTransformConfig transform = signals::tactile_transform_config_from_json(
        JsonFields(estimator["signals"], "signals", "configs/estimator_cwt_cnn.json"));
    const auto report = signals::render_transform(episode, transform, pictures_dir);
    for (const auto& file : report.files) {
      if (fs::path(file).extension() == ".png") pictures.push_back(file);
    }
    std::printf("  %s, step %lld\n", failure_file.c_str(), static_cast<long long>(report.step));
  }
  Json cnn, mlp;
  {
    Stage stage(3, kStages, "Train and evaluate the CWT+CNN affordance estimator");
    cnn = train_and_evaluate("cwt_cnn", options, data_dir, options.out_dir + "/runs/cwt_cnn");
    cnn["train_wall_s"] = stage.elapsed_s();
    pictures.push_back(options.out_dir + "/runs/cwt_cnn/confusion.png");
  }
  {
    Stage stage(4, kStages, "Train and evaluate the seq-MLP baseline");
    mlp = train_and_evaluate("seq_mlp", options, data_dir, options.out_dir + "/runs/seq_mlp");
    mlp["train_wall_s"] = stage.elapsed_s();
    pictures.push_back(options.out_dir + "/runs/seq_mlp/confusion.png");
    print_table1(cnn, mlp);
  }
  summary["estimators"] = {{"cwt_cnn", cnn}, {"seq_mlp", mlp}};
  std::string bundle_dir = options.out_dir + "/bundle";
  {
    Stage stage(5, kStages, "Export a runtime bundle: the CWT+CNN estimator + scripted policy");
    runtime::ExportOptions exporting;
    exporting.estimator_run = options.out_dir + "/runs/cwt_cnn";
    exporting.policy = "scripted";
    exporting.out_dir = bundle_dir;
    const Json manifest = runtime::export_bundle(exporting);
    std::printf("  %s: estimator %s, policy %s (the scripted expert drives through the runtime)\n",
                bundle_dir.c_str(), manifest["models"]["estimator"].value("type", "?").c_str(),
                manifest["models"]["policy"].value("type", "?").c_str());
    summary["bundle"] = bundle_dir;
  }
  {
    Stage stage(6, kStages,
                "Closed-loop rollouts through the runtime, both torques, with and without "
                "recovery");
    const sim::SimConfig config = sim::load_sim_config(data_path("configs/sim_unscrew.json"));
    Json rollouts = Json::object();
    std::vector<std::string> rows;
    for (const bool recovery : {true, false}) {
      for (const auto* torque : {"sufficient", "insufficient"}) {
        const std::string name = std::string(torque) + (recovery ? "_recovery" : "_no_recovery");
        rollout::ClosedLoopOptions closed;
        closed.bundle_dir = bundle_dir;
        closed.out_dir = options.out_dir + "/rollouts/" + name;
        closed.rollouts = options.rollouts;
        closed.torque = sim::parse_torque_condition(torque, "torque");
        closed.seed = options.seed + 1000;
        closed.workers = workers;
        closed.recovery = recovery;
        closed.progress = options.progress;
        const Json result = rollout::run_closed_loop_rollouts(config, closed);
        char row[256];
        std::snprintf(row, sizeof row, "  %-14s %-10s %8s of %-4lld %10lld %12lld %9.2f ms", torque,
                      recovery ? "on" : "off", percent(result.value("success_rate", 0.0)).c_str(),
                      static_cast<long long>(options.rollouts),
                      static_cast<long long>(result.value("recoveries", int64_t{0})),
                      static_cast<long long>(result.value("false_alarms", int64_t{0})),
                      result["latency_ms"].value("p99", 0.0));
        rows.push_back(row);
        rollouts[name] = result;
        for (const auto& r : result["rollouts"]) {
          if (r.contains("timeline") && r.value("index", int64_t{-1}) == 0) {
            pictures.push_back(r["timeline"].get<std::string>());
          }
        }
      }
    }
    std::printf("\nTask success, scripted policy through the runtime:\n");
    std::printf("  %-14s %-10s %16s %10s %12s %12s\n", "torque", "recovery", "task success",
                "recoveries", "false alarms", "step p99");
    for (const auto& row : rows) std::printf("%s\n", row.c_str());
    summary["rollouts"] = rollouts;
  }
  const double total_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - demo_start).count();
  summary["wall_s"] = total_s;
  summary["pictures"] = pictures;
  write_json_atomic(options.out_dir + "/demo.json", summary);
  std::printf("\nPictures:\n");
  for (const auto& p : pictures) std::printf("  %s\n", p.c_str());
  std::printf("Summary: %s/demo.json (demo took %s)\n", options.out_dir.c_str(),
              format_duration(total_s).c_str());
  return summary;
}

}  // namespace craft
