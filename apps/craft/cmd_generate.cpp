// craft generate: scripted demonstrations in the MuJoCo unscrew simulator (episode files and
// dataset.json); --record-recovery writes the recovery trajectory file instead. Every flag's
// default is the library's (sim::GenerateOptions).

#include <cstdio>
#include <iostream>

#include "cli.h"
#include "core/error.h"
#include "sim/generate.h"
#include "sim/recovery.h"

namespace craft::cli {

void register_generate(CLI::App& root, CommandTable& table) {
  struct Args {
    sim::GenerateOptions generate;
    bool no_images = false;
    std::string config;
    std::vector<std::string> overrides;
    std::string record_recovery;
  };
  auto args = std::make_shared<Args>();
  sim::GenerateOptions& generate = args->generate;
  CLI::App* app = root.add_subcommand(
      "generate", "Generate scripted demonstrations in the MuJoCo unscrew simulator");
  app->add_option("--out", generate.out_dir,
                  "output folder (episode_000000.hdf5 ..., dataset.json)");
  app->add_option("--episodes", generate.episodes, "number of episodes (paper scale: 200)");
  app->add_option("--torque", generate.torque,
                  "driver torque condition; both = alternate, half each")
      ->check(CLI::IsMember({"sufficient", "insufficient", "both"}))
      ->capture_default_str();
  app->add_option("--seed", generate.seed, "base seed; episode i uses a seed derived from it and i")
      ->capture_default_str();
  app->add_option("--workers", generate.workers,
                  "parallel workers (threads, each with its own MuJoCo model and EGL context)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app->add_flag("--no-images", args->no_images, "do not render the cameras (fast)");
  app->add_option("--config", args->config, "a SimConfig JSON file (configs/sim_unscrew.json)");
  app->add_option("--set", args->overrides, "override a SimConfig field: key=value (repeatable)");
  app->add_option("--image-gzip", generate.image_gzip_level,
                  "gzip level of the image datasets (0 = none)")
      ->check(CLI::Range(0, 9))
      ->capture_default_str();
  app->add_option("--record-recovery", args->record_recovery,
                  "write the recovery trajectory (assets/recovery_left_arm.json) to this file and "
                  "exit");
  table.add(app, [args, &table]() {
    sim::SimConfig config = sim::load_sim_config(args->config, args->overrides);
    if (!args->record_recovery.empty()) {
      const auto trajectory = sim::record_recovery_trajectory(config);
      runtime::save_recovery_trajectory(args->record_recovery, trajectory);
      std::cout << "wrote " << args->record_recovery << " (" << trajectory.waypoints.size()
                << " waypoints)\n";
      return 0;
    }
    sim::GenerateOptions& options = args->generate;
    if (options.out_dir.empty()) throw UsageError("--out is required");
    if (args->no_images) config.render = false;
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
