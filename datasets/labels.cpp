#include "datasets/labels.h"

#include <algorithm>
#include <filesystem>
#include <set>

#include "core/fs.h"
#include "core/progress.h"
#include "core/text.h"
#include "datasets/episode.h"

namespace craft::datasets {

namespace {

constexpr const char* kSourcePrefix = "craft label";

std::string trimmed(const std::string& text) {
  const size_t begin = text.find_first_not_of(" \t\r");
  if (begin == std::string::npos) return "";
  return text.substr(begin, text.find_last_not_of(" \t\r") - begin + 1);
}

/// "a, b, c and 4 more".
std::string some_of(const std::vector<std::string>& names) {
  constexpr size_t kShown = 5;
  std::vector<std::string> shown(
      names.begin(), names.begin() + static_cast<std::ptrdiff_t>(std::min(kShown, names.size())));
  std::string text = join(shown);
  if (names.size() > kShown) text += " and " + std::to_string(names.size() - kShown) + " more";
  return text;
}

/// [N, C] channels the onset is looked for in.
std::vector<float> onset_channels(const Episode& episode, signals::OnsetChannels channels,
                                  int64_t& count) {
  const NdArray<float> values = channels == signals::OnsetChannels::kMagnitude
                                    ? tactile_magnitudes(episode)
                                    : episode.tactile;
  count = values.dim(0) > 0 ? static_cast<int64_t>(values.data.size()) / values.dim(0) : 0;
  return values.data;
}

/// Every reason the folder cannot be labelled, before any file is written.
void check_labelling(const std::vector<std::string>& files,
                     const std::map<std::string, Outcome>& outcomes, const std::string& data_dir,
                     const std::string& outcomes_name, bool overwrite) {
  std::vector<std::string> problems, unlisted, no_tactile, labelled_otherwise;
  std::set<std::string> present;
  for (const std::string& file : files) {
    const std::string name = std::filesystem::path(file).filename().string();
    present.insert(name);
    if (!outcomes.count(name)) unlisted.push_back(name);
    const EpisodeSummary summary = inspect_episode(file);
    if (!summary.valid()) throw EpisodeError(file, summary.problems);
    if (summary.num_tactile_samples == 0) no_tactile.push_back(name);
    if (summary.has_labels && !overwrite && summary.labels_source.rfind(kSourcePrefix, 0) != 0) {
      labelled_otherwise.push_back(name);
    }
  }
  std::vector<std::string> missing;
  for (const auto& [name, outcome] : outcomes) {
    if (!present.count(name)) missing.push_back(name);
  }
  if (!unlisted.empty()) {
    problems.push_back(std::to_string(unlisted.size()) + " episodes have no outcome in " +
                       outcomes_name + ": " + some_of(unlisted));
  }
  if (!missing.empty()) {
    problems.push_back(std::to_string(missing.size()) + " outcomes of " + outcomes_name +
                       " name no episode file here: " + some_of(missing));
  }
  if (!no_tactile.empty()) {
    problems.push_back(
        std::to_string(no_tactile.size()) +
        " episodes have no tactile stream to find the contact in: " + some_of(no_tactile));
  }
  if (!labelled_otherwise.empty()) {
    problems.push_back(std::to_string(labelled_otherwise.size()) +
                       " episodes have labels that craft label did not make (--overwrite "
                       "replaces them): " +
                       some_of(labelled_otherwise));
  }
  if (problems.empty()) return;
  std::string message = data_dir + ": cannot label the episodes:";
  for (const auto& p : problems) message += "\n  - " + p;
  throw Error(message);
}

}  // namespace

std::map<std::string, Outcome> read_outcomes_csv(const std::string& path) {
  std::map<std::string, Outcome> outcomes;
  const std::vector<std::string> lines = split(read_file(path), '\n');
  for (size_t i = 0; i < lines.size(); ++i) {
    const std::string line = trimmed(lines[i]);
    if (line.empty() || line[0] == '#') continue;
    const std::string where = path + ":" + std::to_string(i + 1);
    const std::vector<std::string> cells = split(line, ',');
    if (cells.size() != 2) {
      throw Error(where + ": expected \"episode,outcome\", found \"" + line + "\"");
    }
    const std::string name = trimmed(cells[0]), outcome = trimmed(cells[1]);
    if (outcomes.empty() && name == "episode" && outcome == "outcome") continue;  // the header
    if (outcomes.count(name)) throw Error(where + ": " + name + ": expected once, found again");
    outcomes[name] = parse_enum<Outcome>(outcome, where, "outcome");
  }
  if (outcomes.empty()) throw Error(path + ": expected episode,outcome rows, found none");
  return outcomes;
}

std::map<std::string, Outcome> recorded_outcomes(const std::string& data_dir) {
  std::map<std::string, Outcome> outcomes;
  std::vector<std::string> without;
  EpisodeReadOptions no_frames;
  no_frames.images = false;
  for (const std::string& file : list_episode_files(data_dir)) {
    const std::string name = std::filesystem::path(file).filename().string();
    const Episode episode = read_episode(file, no_frames);
    if (episode.outcome.empty()) {
      without.push_back(name);
    } else {
      outcomes[name] = parse_enum<Outcome>(episode.outcome, file, "attribute outcome");
    }
  }
  if (!without.empty()) {
    throw Error(data_dir + ": " + std::to_string(without.size()) +
                " episodes recorded no outcome (attribute outcome): " + some_of(without) +
                "; give every episode's outcome with --outcomes FILE.csv");
  }
  return outcomes;
}

std::vector<uint8_t> labels_from_onset(int64_t steps, int64_t onset_step, Outcome outcome) {
  const uint8_t after = static_cast<uint8_t>(outcome == Outcome::kFailure ? Affordance::kFailure
                                                                          : Affordance::kSuccess);
  std::vector<uint8_t> labels(static_cast<size_t>(steps),
                              static_cast<uint8_t>(Affordance::kNoContact));
  if (onset_step < 0) return labels;
  std::fill(labels.begin() + std::min(steps, onset_step), labels.end(), after);
  return labels;
}

int64_t step_of_sample(const std::vector<int64_t>& step_ends, int64_t sample) {
  const auto it = std::upper_bound(step_ends.begin(), step_ends.end(), sample);
  return it == step_ends.end() ? static_cast<int64_t>(step_ends.size()) - 1
                               : static_cast<int64_t>(it - step_ends.begin());
}

int64_t onset_step(const Episode& episode, const signals::OnsetConfig& config) {
  int64_t channels = 0;
  const std::vector<float> values = onset_channels(episode, config.channels, channels);
  const signals::Onset onset =
      signals::detect_onset(values, channels, episode.tactile_rate_hz, config);
  return onset.sample < 0 ? -1 : step_of_sample(tactile_step_ends(episode), onset.sample);
}

LabelReport label_from_outcomes(const std::string& data_dir,
                                const std::map<std::string, Outcome>& outcomes,
                                const LabelOptions& options) {
  options.onset.validate("craft label");
  const std::vector<std::string> files = list_episode_files(data_dir);
  const std::string outcomes_name =
      options.outcomes_file.empty()
          ? std::string("the recorded outcomes")
          : std::filesystem::path(options.outcomes_file).filename().string();
  check_labelling(files, outcomes, data_dir, outcomes_name, options.overwrite);
  LabelReport report;
  report.data_dir = data_dir;
  report.source = std::string(kSourcePrefix) + " from " + outcomes_name +
                  ": no-contact until the contact onset (" + options.onset.text() +
                  "), then the outcome";
  Progress progress("label", static_cast<int64_t>(files.size()), "episode", options.progress);
  for (const std::string& file : files) {
    Episode episode = read_episode(file);
    LabelledEpisode e;
    e.file = std::filesystem::path(file).filename().string();
    e.outcome = outcomes.at(e.file);
    e.steps = episode.num_steps();
    e.onset_step = onset_step(episode, options.onset);
    const double t0 = episode.t.empty() ? 0.0 : episode.t.front();
    if (e.onset_step >= 0) {
      e.onset_s = episode.t.empty() ? static_cast<double>(e.onset_step) / episode.control_rate_hz
                                    : episode.t[static_cast<size_t>(e.onset_step)] - t0;
    }
    episode.labels = labels_from_onset(e.steps, e.onset_step, e.outcome);
    episode.labels_source = report.source;
    write_episode(file, episode);
    report.episodes.push_back(e);
    progress.update(static_cast<int64_t>(report.episodes.size()));
  }
  progress.finish();
  return report;
}

}  // namespace craft::datasets
