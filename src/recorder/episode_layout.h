#pragma once
// The parts of an episode file that do not grow with its length: the root attributes and the
// names (docs/episode-format.md). datasets' write_episode and the recorder both write them here,
// so a recorded file and a written one hold the same objects.

#include <hdf5.h>

#include <cstdint>
#include <string>
#include <vector>

#include "domain/episode.h"

namespace craft::recorder {

/// The oldest format version that holds `header`, so that older readers still take the paper's
/// files: 2 only for what version 1 cannot say (another geometry, names, per-sensor layouts), 3
/// for joint or action names. `tactile_sample_shape` is [S, M] or [S, M, 3], empty without
/// tactile data.
int written_format_version(const Episode& header, const std::vector<int64_t>& tactile_sample_shape);

/// sim, craft_format, control_rate_hz, tactile_rate_hz (with tactile data), torque_condition,
/// task, labels_source and outcome, as `header` has them.
void write_root_attributes(hid_t file, const Episode& header,
                           const std::vector<int64_t>& tactile_sample_shape,
                           const std::string& where);

/// tactile_layout_mm, tactile_names and joint_names under `observations`, action_names under
/// `file`: those `header` has.
void write_names(hid_t file, hid_t observations, const Episode& header, const std::string& where);

}  // namespace craft::recorder
