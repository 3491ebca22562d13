#pragma once
// `craft demo`: the whole pipeline end to end on the built-in simulator, sized for a laptop:
// generate scripted demonstrations, picture one episode's mechanoreceptor transform, train and
// evaluate both affordance estimators (the paper's Table 1 side by side), export a runtime
// bundle (the CWT+CNN estimator with the scripted expert as its external policy), and run
// closed-loop rollouts through the runtime under both torques, with and without recovery.

#include <cstdint>
#include <string>

#include "core/config.h"

namespace craft {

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

/// Runs the demo, printing each stage's result on stdout; writes out_dir/demo.json (a summary
/// with every figure and picture path) and returns it.
Json run_demo(const DemoOptions& options);

}  // namespace craft
