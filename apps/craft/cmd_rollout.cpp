// craft rollout: runs a policy in the MuJoCo unscrew simulator and scores task success.
// With --bundle the loop goes through the robot runtime (perception, estimator, filter, mode
// switch and recovery), the code path a robot runs; without it, the scripted expert runs open
// loop as it does for the demonstrations. Every flag's default is the library's
// (rollout::ClosedLoopOptions).

#include <cmath>
#include <cstdio>

#include "cli.h"
#include "core/error.h"
#include "core/text.h"
#include "rollout/closed_loop.h"
#include "sim/generate.h"

namespace craft::cli {

namespace {

struct RolloutArgs {
  rollout::ClosedLoopOptions loop;
  std::string policy;
  std::string torque = sim::torque_condition_name(rollout::ClosedLoopOptions{}.torque);
  std::string config;
  std::vector<std::string> overrides;
  bool no_recovery = false;
  bool no_timeline = false;
  std::string fault = "none";
};

void print_faults(const rollout::ClosedLoopSummary& summary) {
  const rollout::FaultSummary f = rollout::summarize_faults(summary.rollouts);
  std::printf(
      "fault %s at %.2f s: injected in %lld rollouts, detected in %lld (latency p50 %.0f ms, "
      "max %.0f ms), %lld recoveries started during the fault, %lld successes (on_fault %s)\n",
      enum_name(summary.fault.kind), summary.fault.at_s, static_cast<long long>(f.injected),
      static_cast<long long>(f.detected), f.latency_p50_ms.value_or(NAN),
      f.latency_max_ms.value_or(NAN), static_cast<long long>(f.false_recoveries),
      static_cast<long long>(f.successes), summary.on_sensor_fault.c_str());
}

int run_through_runtime(RolloutArgs& args, bool quiet) {
  if (!args.policy.empty() && args.policy != "scripted") {
    throw UsageError("--policy: expected scripted (or none: the bundle's policy), found " +
                     args.policy);
  }
  rollout::ClosedLoopOptions& options = args.loop;
  options.torque = sim::parse_torque_condition(args.torque, "--torque");
  options.recovery = !args.no_recovery;
  options.timeline = !args.no_timeline;
  options.progress = !quiet;
  options.require_external_policy = args.policy == "scripted";
  options.fault.kind = parse_enum<rollout::FaultKind>(args.fault, "craft rollout", "--fault");
  const rollout::ClosedLoopSummary summary =
      rollout::run_closed_loop_rollouts(sim::load_sim_config(args.config, args.overrides), options);
  std::printf(
      "%s torque, %lld rollouts, recovery %s: success rate %s, %lld recoveries, %lld false "
      "alarms; runtime step p50 %.2f ms, p99 %.2f ms, %lld deadline misses; %s/summary.json\n",
      args.torque.c_str(), static_cast<long long>(options.rollouts),
      // The bundle's own switch can turn recovery off too (export --no-recovery).
      summary.recovery ? "on" : "off", percent_text(summary.success_rate).c_str(),
      static_cast<long long>(summary.recoveries), static_cast<long long>(summary.false_alarms),
      summary.step_latency.p50_ms, summary.step_latency.p99_ms,
      static_cast<long long>(summary.deadline_misses), options.out_dir.c_str());
  const rollout::PerceptionScores& p = summary.perception;
  std::printf(
      "perception against the plant's truth: z %s (raw argmax %s) of %.1f s; "
      "confirmed failure while not failing %.2f s (%s), failure not confirmed %.2f s\n",
      percent_text(p.confirmed_accuracy()).c_str(), percent_text(p.raw_accuracy()).c_str(),
      p.scored_s, p.false_failure_s,
      percent_text(p.scored_s > 0 ? p.false_failure_s / p.scored_s : 0.0).c_str(),
      p.missed_failure_s);
  if (options.fault.kind != rollout::FaultKind::kNone) print_faults(summary);
  return 0;
}

int run_scripted(const RolloutArgs& args, bool quiet) {
  if (args.loop.video) {
    throw NotImplementedError(
        "craft rollout --video without --bundle (MP4 of the plain scripted rollouts)");
  }
  if (args.no_recovery) throw UsageError("--no-recovery needs --bundle (the closed loop)");
  if (args.loop.realtime) throw UsageError("--realtime needs --bundle (the closed loop)");
  if (args.loop.record) throw UsageError("--record needs --bundle (the closed loop)");
  if (args.fault != "none")
    throw UsageError("--fault needs --bundle (the runtime's sensor health)");
  if (!args.policy.empty() && args.policy != "scripted") {
    throw NotImplementedError("craft rollout --policy " + args.policy + " (learned policies)");
  }
  sim::SimConfig config = sim::load_sim_config(args.config, args.overrides);
  config.render = false;  // the scripted expert reads ground truth, not images
  sim::RolloutOptions options;
  options.out_dir = args.loop.out_dir;
  options.rollouts = args.loop.rollouts;
  options.torque = sim::parse_torque_condition(args.torque, "--torque");
  options.seed = args.loop.seed;
  options.workers = args.loop.workers;
  options.progress = !quiet;
  const sim::ScriptedRolloutSummary summary = sim::run_scripted_rollouts(config, options);
  std::printf("%s torque, %lld rollouts: success rate %s (screw out %s); %s/summary.json\n",
              args.torque.c_str(), static_cast<long long>(options.rollouts),
              percent_text(summary.success_rate).c_str(),
              percent_text(summary.screw_out_rate).c_str(), options.out_dir.c_str());
  return 0;
}

}  // namespace

void register_rollout(CLI::App& root, CommandTable& table) {
  auto args = std::make_shared<RolloutArgs>();
  rollout::ClosedLoopOptions& loop = args->loop;
  CLI::App* app =
      root.add_subcommand("rollout", "Run closed-loop rollouts in the MuJoCo simulator");
  app->add_option("--bundle", loop.bundle_dir,
                  "a `craft export` bundle: run closed loop through the robot runtime");
  app->add_option("--policy", args->policy,
                  "scripted: the scripted expert (with --bundle: as the bundle's external "
                  "policy); default: the bundle's policy, or scripted without --bundle");
  app->add_flag("--no-recovery", args->no_recovery,
                "with --bundle: report failures but keep the policy driving");
  app->add_option("--reset-delay", loop.reset_delay_s,
                  "with --bundle: seconds the simulated operator waits at the safe pose before "
                  "resetting the torque")
      ->capture_default_str();
  app->add_option("--max-duration", loop.max_duration_s,
                  "with --bundle: seconds before a rollout is stopped and scored")
      ->capture_default_str();
  app->add_flag("--realtime", loop.realtime,
                "with --bundle: pace the control steps at the control rate on the wall clock, "
                "as a robot's loop (the simulator alone runs faster)");
  app->add_flag("--no-timeline", args->no_timeline,
                "with --bundle: skip the per-rollout timeline PNGs");
  app->add_flag("--record", loop.record,
                "write each rollout as an episode file, rollout_<i>.hdf5, recorded while it runs");
  app->add_flag("--video", loop.video,
                "with --bundle: also write rollout_<i>.mp4 (every camera at the control rate)");
  app->add_option("--fault", args->fault,
                  "with --bundle: inject a sensor fault into what the runtime sees")
      ->check(CLI::IsMember({"none", "frozen", "saturated", "dropout", "clock"}))
      ->capture_default_str();
  app->add_option("--fault-at", loop.fault.at_s, "with --fault: its onset, seconds into a rollout")
      ->capture_default_str();
  app->add_option("--fault-for", loop.fault.for_s,
                  "with --fault: how long it lasts, seconds (0: to the end of the rollout)")
      ->capture_default_str();
  app->add_option("--fault-sensor", loop.fault.sensor,
                  "with --fault frozen|saturated: which tactile sensor (pad) fails")
      ->capture_default_str();
  app->add_option("--torque", args->torque, "driver torque condition")
      ->check(CLI::IsMember({"sufficient", "insufficient"}))
      ->capture_default_str();
  app->add_option("--rollouts", loop.rollouts, "number of rollouts")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app->add_option("--seed", loop.seed, "base seed; rollout i uses a seed derived from it and i")
      ->capture_default_str();
  app->add_option("--out", loop.out_dir, "output folder (summary.json)")->required();
  app->add_option("--workers", loop.workers, "parallel workers (threads)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app->add_option("--config", args->config, "a SimConfig JSON file (configs/sim_unscrew.json)");
  app->add_option("--set", args->overrides, "override a SimConfig field: key=value (repeatable)");
  table.alias(app, "require_external_policy", "--policy scripted");
  table.add(app, [args, &table]() {
    const bool quiet = table.globals().quiet;
    return args->loop.bundle_dir.empty() ? run_scripted(*args, quiet)
                                         : run_through_runtime(*args, quiet);
  });
}

}  // namespace craft::cli
