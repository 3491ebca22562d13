#include "train/data_checks.h"

#include <algorithm>
#include <array>
#include <cstdio>
#include <map>

#include "core/stats.h"
#include "core/text.h"
#include "estimator/estimator_input.h"

namespace craft::train {

namespace {

/// The estimator config names the transform's settings "signals.*" (the transform's own
/// errors say "tactile.*").
std::string in_estimator_config(std::string message) {
  for (size_t at = message.find("tactile."); at != std::string::npos;
       at = message.find("tactile.", at + 1)) {
    if (at == 0 || message[at - 1] == ' ') message.replace(at, 8, "signals.");
  }
  return message;
}

/// "signals.ra1_high_hz" of an error "<file>: tactile.ra1_high_hz: expected ...": the part that
/// episodes of other rates share, to count them together.
std::string setting_of(const std::string& message, const std::string& file) {
  const std::string rest =
      message.rfind(file + ": ", 0) == 0 ? message.substr(file.size() + 2) : message;
  return in_estimator_config(rest.substr(0, rest.find(": expected")));
}

/// The episodes whose rate the bands do not fit, one line per setting with a count and the
/// first episode's message, and the bands that would fit them all; those that fit, in `usable`.
void add_rate_problems(const std::vector<datasets::EstimatorEpisodeInfo>& infos,
                       const signals::TactileTransformConfig& signals,
                       std::vector<const datasets::EstimatorEpisodeInfo*>& usable,
                       std::vector<std::string>& problems) {
  std::map<std::string, std::pair<int64_t, std::string>> refused;  // setting -> count, first
  double lowest_hz = 0.0;
  for (const auto& info : infos) {
    if (lowest_hz == 0.0 || info.tactile_rate_hz < lowest_hz) lowest_hz = info.tactile_rate_hz;
    try {
      signals.resolved(info.tactile_rate_hz, info.path);
      usable.push_back(&info);
    } catch (const Error& e) {
      auto& [count, first] = refused[setting_of(e.what(), info.path)];
      if (count++ == 0) first = in_estimator_config(e.what());
    }
  }
  bool bands = false;
  for (const auto& [setting, entry] : refused) {
    problems.push_back(std::to_string(entry.first) + " of " + std::to_string(infos.size()) +
                       " episodes refuse " + setting + ", e.g. " + entry.second);
    bands = bands || setting.find("_hz") != std::string::npos;
  }
  if (bands) {
    problems.back() += "; bands that fit every episode (the lowest rate is " +
                       number_text(lowest_hz) + " Hz): --set " +
                       signals::bands_for_rate(lowest_hz, signals).settings("signals.") +
                       " (docs/signals.md, \"Bands for low rates\")";
  }
}

/// Seconds of the episodes, "0.4-1.4 s (median 0.8 s)".
std::string durations_text(const std::vector<const datasets::EstimatorEpisodeInfo*>& infos) {
  std::vector<double> seconds;
  for (const auto* info : infos) {
    seconds.push_back(info->times_s.size() > 1 ? info->times_s.back() - info->times_s.front()
                                               : 0.0);
  }
  char text[96];
  std::snprintf(text, sizeof text, "%.2f-%.2f s (median %.2f s)",
                *std::min_element(seconds.begin(), seconds.end()),
                *std::max_element(seconds.begin(), seconds.end()), percentile(seconds, 50.0));
  return text;
}

/// Episodes no longer than the input history: a problem when they are most of them.
void add_length_problems(const std::vector<const datasets::EstimatorEpisodeInfo*>& usable,
                         const estimator::EstimatorConfig& config,
                         std::vector<std::string>& problems) {
  int64_t shorter = 0;
  for (const auto* info : usable) {
    if (datasets::first_complete_step(*info, config.signals) >=
        static_cast<int64_t>(info->labels.size())) {
      ++shorter;
    }
  }
  if (usable.empty() || 2 * shorter <= static_cast<int64_t>(usable.size())) return;
  const double rate = usable.front()->tactile_rate_hz;
  const double history_s =
      static_cast<double>(estimator::complete_history_samples(config.signals, rate)) / rate;
  char text[512];
  std::snprintf(text, sizeof text,
                "%lld of %zu episodes are no longer than the estimator's input history of %.2f s "
                "at %g Hz (signals.num_frames x signals.frame_length_s, within "
                "signals.cwt_window_s), and give it no window; the episodes last %s: shorten "
                "the frames and the CWT window to fit",
                static_cast<long long>(shorter), usable.size(), history_s, rate,
                durations_text(usable).c_str());
  problems.push_back(text);
}

/// Steps per class after the input history, over the episodes named `names`.
std::array<int64_t, kNumAffordances> class_steps(
    const std::vector<const datasets::EstimatorEpisodeInfo*>& usable,
    const std::vector<std::string>& names, const signals::TactileTransformConfig& signals) {
  std::array<int64_t, kNumAffordances> counts{};
  for (const auto* info : usable) {
    if (std::find(names.begin(), names.end(), info->name) == names.end()) continue;
    for (size_t t = static_cast<size_t>(datasets::first_complete_step(*info, signals));
         t < info->labels.size(); ++t) {
      ++counts[info->labels[t]];
    }
  }
  return counts;
}

void add_class_problems(const std::vector<const datasets::EstimatorEpisodeInfo*>& usable,
                        const EpisodeSplit& split, const estimator::EstimatorConfig& config,
                        std::vector<std::string>& problems) {
  for (const auto& [side, names] :
       {std::pair<const char*, const std::vector<std::string>*>{"training", &split.train},
        {"validation", &split.val}}) {
    if (names->empty()) continue;  // the split's own problem
    const auto counts = class_steps(usable, *names, config.signals);
    std::vector<std::string> empty;
    for (const std::string& name : config.data.classes) {
      const auto k = std::find(affordance_names().begin(), affordance_names().end(), name) -
                     affordance_names().begin();
      if (counts[static_cast<size_t>(k)] == 0) empty.push_back(name);
    }
    if (empty.empty()) continue;
    problems.push_back("the " + std::string(side) + " episodes (" + std::to_string(names->size()) +
                       ") have no " + join(empty, ", ") +
                       " steps after the input history (no-contact / success / failure: " +
                       std::to_string(counts[0]) + " / " + std::to_string(counts[1]) + " / " +
                       std::to_string(counts[2]) + " steps): record episodes of every class" +
                       (std::string(side) == "validation" ? ", raise data.val_fraction" : "") +
                       ", or leave the class out of data.classes if the data has none by design");
  }
}

}  // namespace

void add_estimator_data_problems(const std::vector<datasets::EstimatorEpisodeInfo>& infos,
                                 const EpisodeSplit& split,
                                 const estimator::EstimatorConfig& config,
                                 std::vector<std::string>& problems) {
  std::vector<const datasets::EstimatorEpisodeInfo*> usable;
  add_rate_problems(infos, config.signals, usable, problems);
  // Windows are counted only when every episode takes part: the class counts of some would
  // mislead.
  if (usable.size() != infos.size()) return;
  const size_t before = problems.size();
  add_length_problems(usable, config, problems);
  if (problems.size() == before) add_class_problems(usable, split, config, problems);
}

void add_problem_of(const std::function<void()>& check, std::vector<std::string>& problems) {
  try {
    check();
  } catch (const Error& e) {
    problems.push_back(e.what());
  }
}

void throw_data_problems(const std::string& data_dir, const std::vector<std::string>& problems) {
  if (problems.empty()) return;
  std::string message = data_dir + ": " + std::to_string(problems.size()) + " problem" +
                        (problems.size() == 1 ? "" : "s") + " with the data and the config:";
  const std::string prefix = data_dir + ": ";  // said once, above
  for (const std::string& p : problems) {
    message += "\n  - " + (p.rfind(prefix, 0) == 0 ? p.substr(prefix.size()) : p);
  }
  throw Error(message);
}

}  // namespace craft::train
