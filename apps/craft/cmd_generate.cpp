// craft generate: scripted demonstrations in the MuJoCo unscrew simulator (episode files and
// dataset.json); --record-recovery writes the recovery trajectory file instead.

#include <cstdio>
#include <iostream>

#include "cli.h"
#include "core/error.h"
#include "sim/generate.h"
#include "sim/recovery.h"

namespace craft::cli {

void register_generate(CLI::App& root, CommandTable& table) {
  struct Args {
    std::string out;
    int64_t episodes = 0;
    std::string torque = "both";
    uint64_t seed = 0;
    int workers = 1;
    bool no_images = false;
    std::string config;
    std::vector<std::string> overrides;
    int gzip = 1;
    std::string record_recovery;
  };
  auto args = std::make_shared<Args>();
  CLI::App* app = root.add_subcommand(
      "generate", "Generate scripted demonstrations in the MuJoCo unscrew simulator");
  app->add_option("--out", args->out, "output folder (episode_000000.hdf5 ..., dataset.json)");
  app->add_option("--episodes", args->episodes, "number of episodes (paper scale: 200)");
  app->add_option("--torque", args->torque, "driver torque condition; both = alternate, half each")
      ->check(CLI::IsMember({"sufficient", "insufficient", "both"}));
  app->add_option("--seed", args->seed, "base seed; episode i uses a seed derived from it and i");
  app->add_option("--workers", args->workers,
                  "parallel workers (threads, each with its own MuJoCo model and EGL context)")
      ->check(CLI::PositiveNumber);
  app->add_flag("--no-images", args->no_images, "do not render the cameras (fast)");
  app->add_option("--config", args->config, "a SimConfig JSON file (configs/sim_unscrew.json)");
  app->add_option("--set", args->overrides, "override a SimConfig field: key=value (repeatable)");
  app->add_option("--image-gzip", args->gzip, "gzip level of the image datasets (0 = none)")
      ->check(CLI::Range(0, 9));
  app->add_option("--record-recovery", args->record_recovery,
                  "write the recovery trajectory (assets/recovery_left_arm.json) to this file and "
                  "exit");
  table.add(app, [args, &table]() {
    sim::SimConfig config = sim::load_sim_config(args->config, args->overrides);
    if (!args->record_recovery.empty()) {
      const auto trajectory = sim::record_recovery_trajectory(config);
      sim::save_recovery_trajectory(args->record_recovery, trajectory);
      std::cout << "wrote " << args->record_recovery << " (" << trajectory.waypoints.size()
                << " waypoints)\n";
      return 0;
    }
    if (args->out.empty()) throw UsageError("--out is required");
    if (args->episodes < 1)
      throw UsageError("--episodes: expected >= 1, found " + std::to_string(args->episodes));
    if (args->no_images) config.render = false;
    sim::GenerateOptions options;
    options.out_dir = args->out;
    options.episodes = args->episodes;
    options.torque = args->torque;
    options.seed = args->seed;
    options.workers = args->workers;
    options.image_gzip_level = args->gzip;
    options.progress = !table.globals().quiet;
    options.config_source = args->config;
    const sim::GenerateSummary summary = sim::generate_dataset(config, options);
    int64_t ok = 0;
    for (const auto& r : summary.records) ok += r.success ? 1 : 0;
    std::printf(
        "%lld episodes (%.1f s simulated) in %.1f s: %.2fx real time, %.1f MB on disk, "
        "%lld with the screw in the tray\n",
        static_cast<long long>(summary.records.size()), summary.simulated_s, summary.wall_s,
        summary.simulated_s / std::max(1e-9, summary.wall_s),
        static_cast<double>(summary.bytes_on_disk) / 1e6, static_cast<long long>(ok));
    return 0;
  });
}

}  // namespace craft::cli
