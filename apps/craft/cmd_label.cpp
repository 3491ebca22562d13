// craft label DATA --outcomes FILE.csv: per-step affordance labels from each episode's outcome,
// with the contact onset found in its tactile stream (datasets/labels.h).

#include <cstdio>
#include <iostream>

#include "cli.h"
#include "core/stats.h"
#include "core/text.h"
#include "datasets/labels.h"

namespace craft::cli {

namespace {

/// "967 episodes labelled (784 success, 183 failure); contact onset at 0.06-0.11 s (median
/// 0.07 s), none found in 0".
std::string label_summary(const datasets::LabelReport& report) {
  int64_t failures = 0;
  std::vector<double> onsets_s;
  std::vector<std::string> none;
  for (const datasets::LabelledEpisode& e : report.episodes) {
    failures += e.outcome == datasets::Outcome::kFailure ? 1 : 0;
    if (e.onset_step >= 0) {
      onsets_s.push_back(e.onset_s);
    } else {
      none.push_back(e.file);
    }
  }
  char line[512];
  std::snprintf(line, sizeof line, "%s: %zu episodes labelled (%lld success, %lld failure)",
                report.data_dir.c_str(), report.episodes.size(),
                static_cast<long long>(static_cast<int64_t>(report.episodes.size()) - failures),
                static_cast<long long>(failures));
  std::string text = line;
  if (!onsets_s.empty()) {
    std::snprintf(line, sizeof line, "; contact onset at %.3f-%.3f s (median %.3f s)",
                  *std::min_element(onsets_s.begin(), onsets_s.end()),
                  *std::max_element(onsets_s.begin(), onsets_s.end()), percentile(onsets_s, 50.0));
    text += line;
  }
  text += "; no onset found in " + std::to_string(none.size()) +
          (none.empty() ? "" : " (all no-contact: " + join(none) + ")");
  return text + "\n  labels_source: " + report.source + "\n";
}

}  // namespace

void register_label(CLI::App& root, CommandTable& table) {
  struct Args {
    std::string data;
    std::string outcomes;
    std::string channels = enum_name(signals::OnsetConfig{}.channels);
    datasets::LabelOptions options;
  };
  auto args = std::make_shared<Args>();
  signals::OnsetConfig& onset = args->options.onset;
  CLI::App* app = root.add_subcommand(
      "label",
      "Label each step of the episodes from their outcomes: no-contact until the "
      "contact onset in the tactile stream, then success or failure");
  app->add_option("data", args->data, "dataset folder of episode files (rewritten in place)")
      ->required();
  app->add_option("--outcomes", args->outcomes,
                  "CSV of episode file name and outcome (success | failure) per row, header "
                  "\"episode,outcome\" optional (default: each file's recorded outcome)");
  app->add_option("--channels", args->channels,
                  "what is compared with its start: magnitude (per taxel; a 1-axis skin's "
                  "value) or axes (each axis of each taxel)")
      ->capture_default_str();
  app->add_option("--baseline-s", onset.baseline_s,
                  "the start each channel is compared with (its median; 3 samples at least)")
      ->capture_default_str();
  app->add_option("--sigmas", onset.sigmas, "threshold in the start's noise (robust sigma)")
      ->capture_default_str();
  app->add_option("--min-fraction", onset.min_fraction,
                  "threshold floor: this share of the channel's largest deviation")
      ->capture_default_str();
  app->add_option("--level", onset.level,
                  "a fixed threshold in the stream's units instead (0 = the two above)")
      ->capture_default_str();
  app->add_option("--hold-s", onset.hold_s,
                  "how long the level must stay past the threshold (2 samples at least)")
      ->capture_default_str();
  app->add_flag("--overwrite", args->options.overwrite,
                "replace labels that craft label did not make (the simulator's, your own)");
  table.add(app, [args, &table]() {
    args->options.onset.channels =
        parse_enum<signals::OnsetChannels>(args->channels, "craft label", "--channels");
    args->options.outcomes_file = args->outcomes;
    args->options.progress = !table.globals().quiet;
    const datasets::LabelReport report = datasets::label_from_outcomes(
        args->data,
        args->outcomes.empty() ? datasets::recorded_outcomes(args->data)
                               : datasets::read_outcomes_csv(args->outcomes),
        args->options);
    std::cout << label_summary(report);
    return 0;
  });
}

}  // namespace craft::cli
