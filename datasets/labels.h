#pragma once
// Labels from outcomes: a user knows each episode's outcome (the screw came out or not), not the
// affordance of every control step. craft label turns the one into the other: no-contact before
// the contact onset that signals/onset.h finds in the tactile stream, then the outcome's class
// (success or failure) to the end. Each labelled file records how (Episode::labels_source).

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "domain/episode.h"
#include "signals/onset.h"

namespace craft::datasets {

/// An episode's outcome, as an outcomes file gives it.
enum class Outcome { kSuccess, kFailure };
constexpr std::array<EnumName<Outcome>, 2> enum_names(Outcome) {
  return {{{Outcome::kSuccess, "success"}, {Outcome::kFailure, "failure"}}};
}

/// An outcomes CSV: "episode,outcome" rows (episode file name, success | failure), an optional
/// header row "episode,outcome". Error naming the file and line of a malformed row, an unknown
/// outcome or an episode given twice.
std::map<std::string, Outcome> read_outcomes_csv(const std::string& path);

/// Each episode's recorded outcome (its `outcome` attribute, Recorder::close), by file name.
/// Error listing the files that recorded none, with the way to give them (--outcomes).
std::map<std::string, Outcome> recorded_outcomes(const std::string& data_dir);

struct LabelOptions {
  std::string outcomes_file;  ///< where the outcomes came from, for messages and labels_source
  signals::OnsetConfig onset;
  /// Replace labels that craft label did not make (the simulator's, your own); without it such
  /// a file is refused.
  bool overwrite = false;
  bool progress = true;
};

/// One labelled episode.
struct LabelledEpisode {
  std::string file;  ///< name in the data folder
  Outcome outcome = Outcome::kSuccess;
  int64_t onset_step = -1;  ///< the first step of the outcome's class; -1: no onset found
  double onset_s = 0.0;     ///< its time from the episode's start
  int64_t steps = 0;
};

struct LabelReport {
  std::string data_dir;
  std::string source;  ///< what every file's labels_source says
  std::vector<LabelledEpisode> episodes;
};

/// Labels every episode of `data_dir` from `outcomes` (each file must have one, and each
/// outcome a file), rewriting the files one by one, atomically. Every problem is found before a
/// file is written: Error lists the episodes without an outcome, the outcomes without an
/// episode, episodes without tactile data and labels made otherwise (unless overwrite).
LabelReport label_from_outcomes(const std::string& data_dir,
                                const std::map<std::string, Outcome>& outcomes,
                                const LabelOptions& options);

/// The per-step labels of one episode: no-contact before `onset_step` (none found: -1, all
/// no-contact), then the outcome's class.
std::vector<uint8_t> labels_from_onset(int64_t steps, int64_t onset_step, Outcome outcome);

/// The control step that owns tactile `sample` (tactile_step_ends).
int64_t step_of_sample(const std::vector<int64_t>& step_ends, int64_t sample);

/// The onset of `episode`'s tactile stream, as the first step of contact (-1: none).
int64_t onset_step(const Episode& episode, const signals::OnsetConfig& config);

}  // namespace craft::datasets
