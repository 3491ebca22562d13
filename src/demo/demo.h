#pragma once
// `craft demo`: the whole pipeline end to end on the built-in simulator, sized for a laptop:
// generate scripted demonstrations, picture one episode's mechanoreceptor transform, train and
// evaluate both affordance estimators (the paper's Table 1 side by side), export a runtime
// bundle (the CWT+CNN estimator with the scripted expert as its external policy), and run
// closed-loop rollouts through the runtime under both torques, with and without recovery.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/config.h"
#include "export/export.h"
#include "rollout/closed_loop.h"
#include "sim/generate.h"
#include "train/estimator_run.h"

namespace craft::demo {

using craft::to_json;  // the field-table to_json beside this namespace's own

struct DemoOptions {
  std::string out_dir = "craft_demo";  ///< refused when it exists and is not empty
  int64_t episodes = 40;               ///< tactile-only demonstrations (half per torque)
  int64_t estimator_epochs = 8;        ///< training epochs of each estimator
  int64_t windows_per_class = 400;     ///< training windows drawn per label
  int64_t rollouts = 4;                ///< closed-loop rollouts per torque and recovery setting
  uint64_t seed = 0;
  int workers = 0;  ///< simulator workers; 0 = every core
  bool progress = true;
};

/// One estimator of Table 1: its training run and its held-out evaluation (eval.json).
struct DemoEstimator {
  train::EstimatorRunResult run;
  train::EstimatorEvaluation evaluation;
  double wall_s = 0.0;  ///< training and evaluation
};

/// What the demo gave: demo.json.
struct DemoSummary {
  std::string out_dir;
  uint64_t seed = 0;
  std::string data_dir;
  int64_t episodes = 0;
  double simulated_s = 0.0;  ///< the demonstrations' simulated time
  double generate_wall_s = 0.0;
  std::map<std::string, DemoEstimator> estimators;  ///< by model: "cwt_cnn", "seq_mlp"
  exporting::ExportResult bundle;
  /// By cell: "<torque>_recovery" or "<torque>_no_recovery".
  std::map<std::string, rollout::ClosedLoopSummary> rollouts;
  std::vector<std::string> pictures;
  double wall_s = 0.0;
};
Json to_json(const DemoSummary& summary);

/// Runs the demo, printing each stage's result on stdout; writes out_dir/demo.json and returns
/// what it holds.
DemoSummary run_demo(const DemoOptions& options);

}  // namespace craft::demo
