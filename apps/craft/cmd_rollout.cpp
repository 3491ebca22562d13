// craft rollout: runs a policy in the MuJoCo unscrew simulator and scores task success.
// Built here: the scripted expert. Learned policies and bundles come with the closed loop.

#include <cstdio>

#include "cli.h"
#include "core/error.h"
#include "sim/generate.h"

namespace craft::cli {

void register_rollout(CLI::App& root, CommandTable& table) {
  struct Args {
    std::string policy = "scripted";
    std::string torque = "sufficient";
    int64_t rollouts = 20;
    uint64_t seed = 0;
    std::string out;
    int workers = 1;
    std::string config;
    std::vector<std::string> overrides;
  };
  auto args = std::make_shared<Args>();
  CLI::App* app =
      root.add_subcommand("rollout", "Run closed-loop rollouts in the MuJoCo simulator");
  app->add_option("--policy", args->policy, "policy to run: scripted (the scripted expert)");
  app->add_option("--torque", args->torque, "driver torque condition")
      ->check(CLI::IsMember({"sufficient", "insufficient"}));
  app->add_option("--rollouts", args->rollouts, "number of rollouts")->check(CLI::PositiveNumber);
  app->add_option("--seed", args->seed, "base seed; rollout i uses a seed derived from it and i");
  app->add_option("--out", args->out, "output folder (summary.json)")->required();
  app->add_option("--workers", args->workers, "parallel workers (threads)")
      ->check(CLI::PositiveNumber);
  app->add_option("--config", args->config, "a SimConfig JSON file (configs/sim_unscrew.json)");
  app->add_option("--set", args->overrides, "override a SimConfig field: key=value (repeatable)");
  table.add(app, [args, &table]() {
    if (args->policy != "scripted") {
      throw NotImplementedError("craft rollout --policy " + args->policy +
                                " (only the scripted expert is built; learned policies and "
                                "bundles come with the closed loop)");
    }
    sim::SimConfig config = sim::load_sim_config(args->config, args->overrides);
    config.render = false;  // the scripted expert reads ground truth, not images
    sim::RolloutOptions options;
    options.out_dir = args->out;
    options.rollouts = args->rollouts;
    options.torque = sim::parse_torque_condition(args->torque, "--torque");
    options.seed = args->seed;
    options.workers = args->workers;
    options.progress = !table.globals().quiet;
    const Json summary = sim::run_scripted_rollouts(config, options);
    std::printf("%s torque, %lld rollouts: success rate %.3f (screw out %.3f); %s/summary.json\n",
                args->torque.c_str(), static_cast<long long>(args->rollouts),
                summary["success_rate"].get<double>(), summary["screw_out_rate"].get<double>(),
                args->out.c_str());
    return 0;
  });
}

}  // namespace craft::cli
