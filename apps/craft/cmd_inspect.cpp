// craft inspect PATH [--json] [--recover]: validates episode files and summarises a dataset;
// --recover closes unfinished recordings at their last complete control step.

#include <cstdio>
#include <iostream>

#include "cli.h"
#include "datasets/episode.h"
#include "datasets/inspect_report.h"

namespace craft::cli {

namespace {

std::string recovery_text(const datasets::RecoveryReport& r) {
  char kept[32];
  std::snprintf(kept, sizeof kept, "%.2f", r.kept_s);
  std::string text = r.path + ": recovered " + std::to_string(r.steps_kept) +
                     " complete control steps (" + kept + " s) of " +
                     std::to_string(r.steps_found) + " begun";
  if (r.tactile_found > 0) {
    text += ", " + std::to_string(r.tactile_kept) + " of " + std::to_string(r.tactile_found) +
            " tactile samples (those up to the last kept step)";
  }
  return text + "; written without labels";
}

/// Recovers the unfinished recordings among `files` (a single file must be one).
int recover(const std::string& path, const std::vector<std::string>& files) {
  int recovered = 0;
  for (const auto& file : files) {
    if (files.size() > 1 && !datasets::inspect_episode(file).unfinished) continue;
    std::cout << recovery_text(datasets::recover_episode(file)) << "\n";
    ++recovered;
  }
  if (files.size() > 1) {
    std::cout << path << ": " << recovered << " unfinished recordings recovered, "
              << files.size() - static_cast<size_t>(recovered) << " files closed already\n";
  }
  return 0;
}

}  // namespace

void register_inspect(CLI::App& root, CommandTable& table) {
  struct Args {
    std::string path;
    bool json = false;
    bool recover = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* app = root.add_subcommand(
      "inspect", "Validate episode files (a file or a dataset folder) and print a summary");
  app->add_option("path", args->path, "an episode file (.hdf5/.h5) or a dataset folder")
      ->required();
  app->add_flag("--json", args->json, "print a machine-readable JSON summary on stdout");
  app->add_flag("--recover", args->recover,
                "close unfinished recordings (a recorder stopped before close) at their last "
                "complete control step, in place");
  table.add(app, [args]() {
    const auto files = datasets::list_episode_files(args->path);
    if (args->recover) return recover(args->path, files);
    std::vector<datasets::EpisodeSummary> summaries;
    summaries.reserve(files.size());
    for (const auto& file : files) summaries.push_back(datasets::inspect_episode(file));
    const datasets::DatasetReport report = datasets::summarize_dataset(args->path, summaries);
    if (args->json) {
      std::cout << to_json(report).dump(2) << "\n";
    } else {
      std::cout << datasets::dataset_report_text(report);
    }
    for (const auto& s : summaries) {
      for (const auto& problem : s.problems) {
        std::fprintf(stderr, "craft inspect: error: %s\n", format_problem(s.path, problem).c_str());
      }
    }
    if (report.robots.size() > 1) {
      std::vector<std::pair<std::string, RobotDescription>> robots;
      for (const auto& s : summaries) {
        if (s.valid()) robots.emplace_back(s.path, s.robot);
      }
      try {
        datasets::require_one_robot(args->path, robots);
      } catch (const Error& e) {
        std::fprintf(stderr, "craft inspect: error: %s\n", e.what());
        return 1;
      }
    }
    if (report.tactile_geometries.size() > 1) {
      std::vector<std::pair<std::string, TactileGeometry>> geometries;
      for (const auto& s : summaries) {
        if (s.tactile_geometry) geometries.emplace_back(s.path, *s.tactile_geometry);
      }
      try {
        datasets::require_one_tactile_geometry(args->path, geometries);
      } catch (const Error& e) {
        std::fprintf(stderr, "craft inspect: error: %s\n", e.what());
        return 1;
      }
    }
    return report.num_invalid == 0 ? 0 : 1;
  });
}

}  // namespace craft::cli
