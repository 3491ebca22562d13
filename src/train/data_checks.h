#pragma once
// What can be checked of a run's data and config before any work, all at once: a user with data
// that does not fit the settings gets every problem in one error, with the numbers and the
// settings that would fit, instead of the first after minutes of transforms.

#include <functional>
#include <string>
#include <vector>

#include "datasets/estimator_dataset.h"
#include "estimator/estimator_config.h"
#include "train/split.h"

namespace craft::train {

/// The problems of an estimator run's episodes under `config`, appended to `problems`: an
/// episode's rate against the bands (grouped by setting), episodes shorter than the input
/// history, and a class with no training or no validation window.
void add_estimator_data_problems(const std::vector<datasets::EstimatorEpisodeInfo>& infos,
                                 const EpisodeSplit& split,
                                 const estimator::EstimatorConfig& config,
                                 std::vector<std::string>& problems);

/// Runs `check`; its Error's message, if any, goes to `problems` (so the checks after it run too).
void add_problem_of(const std::function<void()>& check, std::vector<std::string>& problems);

/// Error "<data_dir>: N problems with the data and the config:" and one line each, unless none.
void throw_data_problems(const std::string& data_dir, const std::vector<std::string>& problems);

}  // namespace craft::train
