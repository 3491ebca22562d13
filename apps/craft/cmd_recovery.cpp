// craft recovery: a recovery trajectory cut from a recorded episode of your robot.

#include <iostream>

#include "cli.h"
#include "core/text.h"
#include "export/recovery_cut.h"

namespace craft::cli {

void register_recovery(CLI::App& root, CommandTable& table) {
  struct Args {
    exporting::RecoveryCut cut;
    std::string joints;
    std::string out;
  };
  auto args = std::make_shared<Args>();
  CLI::App* app = root.add_subcommand(
      "recovery",
      "Cut a recovery trajectory from a recorded episode (for craft export --recovery)");
  app->add_option("--episode", args->cut.episode, "the episode file to cut from")->required();
  app->add_option("--from", args->cut.from_s, "the first step's time, s (the episode's clock)")
      ->required();
  app->add_option("--to", args->cut.to_s, "the last step's time, s")->required();
  app->add_option("--joints", args->joints,
                  "the action entries to replay, comma-separated names (default: all); the "
                  "others hold their command during the recovery");
  app->add_option("--out", args->out, "the recovery JSON to write")->required();
  table.alias(app, "from_s", "--from");
  table.alias(app, "to_s", "--to");
  table.add(app, [args]() {
    if (!args->joints.empty()) args->cut.joints = split(args->joints, ',');
    const runtime::RecoveryTrajectory trajectory = exporting::cut_recovery(args->cut);
    runtime::save_recovery_trajectory(args->out, trajectory);
    std::cout << "wrote " << args->out << ": " << trajectory.waypoints.size() << " waypoints at "
              << number_text(trajectory.control_rate_hz) << " Hz over " << join(trajectory.joints)
              << " (" << trajectory.description << ")\n";
    return 0;
  });
}

}  // namespace craft::cli
