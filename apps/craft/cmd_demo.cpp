// craft demo: the README's main job (src/demo/demo.h).

#include "cli.h"
#include "demo/demo.h"

namespace craft::cli {

void register_demo(CLI::App& root, CommandTable& table) {
  auto options = std::make_shared<demo::DemoOptions>();
  CLI::App* app = root.add_subcommand(
      "demo",
      "Run the pipeline end to end on the simulator: generate, transform, train and "
      "evaluate both estimators, export a bundle, closed-loop rollouts with and without "
      "recovery");
  app->add_option("--out", options->out_dir, "output folder (new or empty)");
  app->add_option("--episodes", options->episodes, "demonstrations to generate (half per torque)")
      ->check(CLI::PositiveNumber);
  app->add_option("--epochs", options->estimator_epochs, "training epochs per estimator")
      ->check(CLI::PositiveNumber);
  app->add_option("--windows-per-class", options->windows_per_class,
                  "training windows drawn per label")
      ->check(CLI::PositiveNumber);
  app->add_option("--rollouts", options->rollouts,
                  "closed-loop rollouts per torque and recovery setting")
      ->check(CLI::PositiveNumber);
  app->add_option("--seed", options->seed, "seed of the whole demo");
  app->add_option("--workers", options->workers, "simulator workers (0 = every core)")
      ->check(CLI::NonNegativeNumber);
  table.alias(app, "estimator_epochs", "--epochs");
  table.add(app, [options, &table]() {
    options->progress = !table.globals().quiet;
    demo::run_demo(*options);
    return 0;
  });
}

}  // namespace craft::cli
