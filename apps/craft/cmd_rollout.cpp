// craft rollout: runs a policy in the MuJoCo unscrew simulator and scores task success.
// With --bundle the loop goes through the robot runtime (perception, estimator, filter, mode
// switch and recovery), the code path a robot runs; without it, the scripted expert runs open
// loop as it does for the demonstrations.

#include <cstdio>

#include "cli.h"
#include "core/error.h"
#include "rollout/closed_loop.h"
#include "sim/generate.h"

namespace craft::cli {

void register_rollout(CLI::App& root, CommandTable& table) {
  struct Args {
    std::string policy;
    std::string torque = "sufficient";
    int64_t rollouts = 20;
    uint64_t seed = 0;
    std::string out;
    int workers = 1;
    std::string config;
    std::vector<std::string> overrides;
    std::string bundle;
    bool no_recovery = false;
    bool video = false;
    bool no_timeline = false;
    bool realtime = false;
    double reset_delay_s = 1.0;
    double max_duration_s = 30.0;
  };
  auto args = std::make_shared<Args>();
  CLI::App* app =
      root.add_subcommand("rollout", "Run closed-loop rollouts in the MuJoCo simulator");
  app->add_option("--bundle", args->bundle,
                  "a `craft export` bundle: run closed loop through the robot runtime");
  app->add_option("--policy", args->policy,
                  "scripted: the scripted expert (with --bundle: as the bundle's external "
                  "policy); default: the bundle's policy, or scripted without --bundle");
  app->add_flag("--no-recovery", args->no_recovery,
                "with --bundle: report failures but keep the policy driving");
  app->add_option("--reset-delay", args->reset_delay_s,
                  "with --bundle: seconds the simulated operator waits at the safe pose before "
                  "resetting the torque");
  app->add_option("--max-duration", args->max_duration_s,
                  "with --bundle: seconds before a rollout is stopped and scored");
  app->add_flag("--realtime", args->realtime,
                "with --bundle: pace the control steps at the control rate on the wall clock, "
                "as a robot's loop (the simulator alone runs faster)");
  app->add_flag("--no-timeline", args->no_timeline,
                "with --bundle: skip the per-rollout timeline PNGs");
  app->add_flag("--video", args->video,
                "with --bundle: also write rollout_<i>.mp4 (every camera at the control rate)");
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
    if (args->video && args->bundle.empty()) {
      throw NotImplementedError(
          "craft rollout --video without --bundle (MP4 of the plain "
          "scripted rollouts)");
    }
    if (!args->bundle.empty()) {
      if (!args->policy.empty() && args->policy != "scripted") {
        throw UsageError("--policy: expected scripted (or none: the bundle's policy), found " +
                         args->policy);
      }
      rollout::ClosedLoopOptions options;
      options.bundle_dir = args->bundle;
      options.out_dir = args->out;
      options.video = args->video;
      options.rollouts = args->rollouts;
      options.torque = sim::parse_torque_condition(args->torque, "--torque");
      options.seed = args->seed;
      options.workers = args->workers;
      options.recovery = !args->no_recovery;
      options.timeline = !args->no_timeline;
      options.realtime = args->realtime;
      options.reset_delay_s = args->reset_delay_s;
      options.max_duration_s = args->max_duration_s;
      options.progress = !table.globals().quiet;
      options.require_external_policy = args->policy == "scripted";
      const Json summary = rollout::run_closed_loop_rollouts(
          sim::load_sim_config(args->config, args->overrides), options);
      const Json& latency = summary["latency_ms"];
      std::printf(
          "%s torque, %lld rollouts, recovery %s: success rate %.3f, %lld recoveries, %lld false "
          "alarms; runtime step p50 %.2f ms, p99 %.2f ms, %lld deadline misses; "
          "%s/summary.json\n",
          args->torque.c_str(), static_cast<long long>(args->rollouts),
          // The bundle's own switch can turn recovery off too (export --no-recovery).
          summary["recovery"].get<bool>() ? "on" : "off", summary["success_rate"].get<double>(),
          static_cast<long long>(summary["recoveries"].get<int64_t>()),
          static_cast<long long>(summary["false_alarms"].get<int64_t>()),
          latency["p50"].get<double>(), latency["p99"].get<double>(),
          static_cast<long long>(summary["deadline_misses"].get<int64_t>()), args->out.c_str());
      return 0;
    }
    if (args->no_recovery) throw UsageError("--no-recovery needs --bundle (the closed loop)");
    if (args->realtime) throw UsageError("--realtime needs --bundle (the closed loop)");
    if (!args->policy.empty() && args->policy != "scripted") {
      throw NotImplementedError("craft rollout --policy " + args->policy + " (learned policies)");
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
