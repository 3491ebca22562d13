#include "demo/demo.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <tuple>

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

namespace craft::demo {

namespace {

namespace fs = std::filesystem;

constexpr int kFailureLabel = static_cast<int>(Affordance::kFailure);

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

DemoEstimator train_and_evaluate(const std::string& model, const DemoOptions& options,
                                 const std::string& data_dir, const std::string& run_dir) {
  const auto start = std::chrono::steady_clock::now();
  const std::string config_path = data_path("configs/estimator_" + model + ".json");
  const Json config = load_config(
      config_path,
      {"train.epochs=" + std::to_string(options.estimator_epochs),
       "data.windows_per_class=" + std::to_string(options.windows_per_class),
       "data.seed=" + std::to_string(options.seed), "train.seed=" + std::to_string(options.seed)});
  train::TrainRunOptions train;
  train.data_dir = data_dir;
  train.out_dir = run_dir;
  train.progress = options.progress;
  DemoEstimator result;
  result.run = train::train_estimator_run(config, config_path, train);
  train::EstimatorEvalOptions eval;
  eval.run_dir = run_dir;
  eval.progress = options.progress;
  result.evaluation = train::evaluate_estimator_run(eval);
  const train::ConfusionMatrix& m = result.evaluation.matrix;
  std::printf("%s (%lld params): accuracy %s, failure recall %s\n%s", model.c_str(),
              static_cast<long long>(result.run.run.num_params), percent_text(m.accuracy()).c_str(),
              percent_text(m.recall(kFailureLabel)).c_str(),
              train::confusion_table_text(m, train::evaluation_title(result.evaluation)).c_str());
  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

void print_table1(const DemoEstimator& cnn, const DemoEstimator& mlp) {
  std::printf("\nTable 1 (held-out steps, episode-wise split):\n");
  std::printf("  %-10s %10s %10s %16s %17s\n", "model", "params", "accuracy", "failure recall",
              "failure precision");
  for (const auto* r : {&mlp, &cnn}) {
    const train::ConfusionMatrix& m = r->evaluation.matrix;
    std::printf("  %-10s %10lld %10s %16s %17s\n", r->run.run.model.c_str(),
                static_cast<long long>(r->run.run.num_params), percent_text(m.accuracy()).c_str(),
                percent_text(m.recall(kFailureLabel)).c_str(),
                percent_text(m.precision(kFailureLabel)).c_str());
  }
  std::printf("  (paper: seq-MLP 74.4%%, CWT+CNN 94.9%% accuracy, 96.2%% failure recall)\n");
}

constexpr int kStages = 6;

void generate_stage(const DemoOptions& options, int workers, DemoSummary& summary) {
  Stage stage(1, kStages, "Generate scripted demonstrations in the MuJoCo simulator");
  sim::SimConfig config = sim::load_sim_config(data_path("configs/sim_unscrew.json"));
  config.render = false;
  sim::GenerateOptions generate;
  generate.out_dir = summary.data_dir;
  generate.episodes = options.episodes;
  generate.seed = options.seed;
  generate.workers = workers;
  generate.progress = options.progress;
  generate.config_source = "configs/sim_unscrew.json (render off)";
  const sim::GenerateSummary g = sim::generate_dataset(config, generate);
  std::vector<datasets::EpisodeSummary> episodes;
  for (const auto& file : datasets::list_episode_files(summary.data_dir)) {
    episodes.push_back(datasets::inspect_episode(file));
  }
  std::cout << datasets::dataset_report_text(
      datasets::summarize_dataset(summary.data_dir, episodes));
  std::printf("  %lld episodes, %.0f s simulated in %s (%.1fx real time)\n",
              static_cast<long long>(g.records.size()), g.simulated_s,
              format_duration(g.wall_s).c_str(), g.wall_s > 0 ? g.simulated_s / g.wall_s : 0.0);
  summary.episodes = static_cast<int64_t>(g.records.size());
  summary.simulated_s = g.simulated_s;
  summary.generate_wall_s = g.wall_s;
}

void transform_stage(DemoSummary& summary) {
  Stage stage(2, kStages, "Mechanoreceptor transform of a failure episode (SA, RA1, RA2)");
  const auto files = datasets::list_episode_files(summary.data_dir);
  std::string failure_file = files.back();
  for (const auto& file : files) {
    if (datasets::inspect_episode(file).torque_condition == "insufficient") {
      failure_file = file;
      break;
    }
  }
  const Episode episode = datasets::read_episode(failure_file);
  const Json estimator = load_json_file(data_path("configs/estimator_cwt_cnn.json"));
  const signals::TactileTransformConfig transform = parse_fields<signals::TactileTransformConfig>(
      JsonFields(estimator["signals"], "signals", "configs/estimator_cwt_cnn.json"));
  const auto report = viz::render_transform(episode, transform, summary.out_dir + "/pictures");
  for (const auto& file : report.files) {
    if (fs::path(file).extension() == ".png") summary.pictures.push_back(file);
  }
  std::printf("  %s, step %lld\n", failure_file.c_str(), static_cast<long long>(report.step));
}

void rollout_stage(const DemoOptions& options, int workers, DemoSummary& summary) {
  Stage stage(6, kStages,
              "Closed-loop rollouts through the runtime, both torques, with and without recovery");
  const sim::SimConfig config = sim::load_sim_config(data_path("configs/sim_unscrew.json"));
  std::vector<std::string> rows;
  for (const bool recovery : {true, false}) {
    for (const auto torque :
         {sim::TorqueCondition::kSufficient, sim::TorqueCondition::kInsufficient}) {
      const std::string torque_name = sim::torque_condition_name(torque);
      const std::string name = torque_name + (recovery ? "_recovery" : "_no_recovery");
      rollout::ClosedLoopOptions closed;
      closed.bundle_dir = summary.bundle.bundle_dir;
      closed.out_dir = options.out_dir + "/rollouts/" + name;
      closed.rollouts = options.rollouts;
      closed.torque = torque;
      closed.seed = options.seed + 1000;
      closed.workers = workers;
      closed.recovery = recovery;
      closed.progress = options.progress;
      const rollout::ClosedLoopSummary result = rollout::run_closed_loop_rollouts(config, closed);
      const rollout::PerceptionScores& p = result.perception;
      char row[256];
      std::snprintf(
          row, sizeof row, "  %-14s %-10s %8s of %-4lld %10lld %12lld %9.2f ms %10s %12s",
          torque_name.c_str(), recovery ? "on" : "off", percent_text(result.success_rate).c_str(),
          static_cast<long long>(options.rollouts), static_cast<long long>(result.recoveries),
          static_cast<long long>(result.false_alarms), result.step_latency.p99_ms,
          percent_text(p.confirmed_accuracy()).c_str(),
          percent_text(p.scored_s > 0 ? p.false_failure_s / p.scored_s : 0.0).c_str());
      rows.push_back(row);
      if (!result.rollouts.empty() && !result.rollouts.front().timeline.empty()) {
        summary.pictures.push_back(result.rollouts.front().timeline);
      }
      summary.rollouts[name] = result;
    }
  }
  std::printf("\nTask success, scripted policy through the runtime:\n");
  std::printf("  %-14s %-10s %16s %10s %12s %12s %10s %12s\n", "torque", "recovery", "task success",
              "recoveries", "false alarms", "step p99", "z correct", "false failure");
  for (const auto& row : rows) std::printf("%s\n", row.c_str());
  std::printf(
      "  (z correct: the confirmed z against the plant's truth over every step; false failure:\n"
      "   the share of time z was confirmed failure while the truth was not)\n");
}

}  // namespace

Json to_json(const DemoSummary& s) {
  Json estimators = Json::object();
  for (const auto& [model, e] : s.estimators) {
    Json entry = to_json(e.evaluation);
    entry["run"] = to_json(e.run);
    entry["train_wall_s"] = e.wall_s;
    estimators[model] = entry;
  }
  Json rollouts = Json::object();
  for (const auto& [name, r] : s.rollouts) rollouts[name] = to_json(r);
  return {{"out_dir", s.out_dir},
          {"seed", s.seed},
          {"dataset",
           {{"dir", s.data_dir},
            {"episodes", s.episodes},
            {"simulated_s", s.simulated_s},
            {"wall_s", s.generate_wall_s}}},
          {"estimators", estimators},
          {"bundle", s.bundle.bundle_dir},
          {"rollouts", rollouts},
          {"pictures", s.pictures},
          {"wall_s", s.wall_s}};
}

DemoSummary run_demo(const DemoOptions& options) {
  if (options.episodes < 10) {
    throw OptionError("episodes",
                      "expected >= 10 (5 per torque setting, so that the 8:2 split holds out one "
                      "of each), found " +
                          std::to_string(options.episodes));
  }
  if (fs::exists(options.out_dir) && !fs::is_empty(options.out_dir)) {
    throw OptionFailure("out_dir", "expected a new or empty folder for the demo, found files in " +
                                       options.out_dir);
  }
  make_dirs(options.out_dir);
  const auto demo_start = std::chrono::steady_clock::now();
  const int workers = options.workers > 0 ? options.workers : hardware_threads();
  DemoSummary summary;
  summary.out_dir = options.out_dir;
  summary.seed = options.seed;
  summary.data_dir = options.out_dir + "/data";
  generate_stage(options, workers, summary);
  transform_stage(summary);
  for (const auto& [index, model, title] :
       {std::tuple{3, "cwt_cnn", "Train and evaluate the CWT+CNN affordance estimator"},
        std::tuple{4, "seq_mlp", "Train and evaluate the seq-MLP baseline"}}) {
    Stage stage(index, kStages, title);
    const std::string run_dir = options.out_dir + "/runs/" + model;
    summary.estimators[model] = train_and_evaluate(model, options, summary.data_dir, run_dir);
    summary.pictures.push_back(run_dir + "/confusion.png");
  }
  print_table1(summary.estimators.at("cwt_cnn"), summary.estimators.at("seq_mlp"));
  {
    Stage stage(5, kStages, "Export a runtime bundle: the CWT+CNN estimator + scripted policy");
    exporting::ExportOptions exporting;
    exporting.estimator_run = options.out_dir + "/runs/cwt_cnn";
    exporting.policy = "scripted";
    exporting.out_dir = options.out_dir + "/bundle";
    summary.bundle = exporting::export_bundle(exporting);
    std::printf("  %s: estimator %s, policy %s (the scripted expert drives through the runtime)\n",
                summary.bundle.bundle_dir.c_str(), summary.bundle.estimator_type.c_str(),
                summary.bundle.policy_type.c_str());
  }
  rollout_stage(options, workers, summary);
  summary.wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - demo_start).count();
  write_json_atomic(options.out_dir + "/demo.json", to_json(summary));
  std::printf("\nPictures:\n");
  for (const auto& p : summary.pictures) std::printf("  %s\n", p.c_str());
  std::printf("Summary: %s/demo.json (demo took %s)\n", options.out_dir.c_str(),
              format_duration(summary.wall_s).c_str());
  return summary;
}

}  // namespace craft::demo
