#pragma once
// What a run folder's run.json says of the data its run trained on, in one field table that
// `craft train` writes (train/run_folder.h's RunRecord embeds it) and that every reader (export,
// eval, the estimator at inference) reads once: the data folder, the tactile rate, the robot,
// and for an estimator run its input window and skin.

#include <cstdint>
#include <string>
#include <vector>

#include "core/config.h"
#include "domain/episode.h"
#include "domain/robot.h"
#include "domain/run_files.h"

namespace craft {

struct RunDataRecord {
  std::string data_dir;
  /// The training data's rates (its first episode's); 0 for a run from before run.json recorded
  /// them, and a tactile rate of 0 for data without tactile.
  double control_rate_hz = 0.0;
  double tactile_rate_hz = 0.0;
  /// The robot of the training data; no joint names for a run from before robots were data.
  RobotDescription robot;
  /// What each command entry did in the data (the default safety limits come from it); none for
  /// a run from before run.json recorded it.
  std::vector<CommandRange> command_ranges;
  /// Estimator runs: one input window, [C, H, W] or [C, L]; empty for policy runs.
  std::vector<int64_t> sample_shape;
  /// Estimator runs: the skin of the data (the channels follow it); a run from before skins were
  /// data trained on the paper's.
  TactileGeometry tactile_geometry = paper_tactile_geometry();
  template <class V>
  void fields(V& v) {
    v("data_dir", data_dir);
    v("control_rate_hz", control_rate_hz);
    v("tactile_rate_hz", tactile_rate_hz);
    v("robot", robot);
    v("command_ranges", command_ranges);
    v("sample_shape", sample_shape);
    v(kRunTactileGeometryKey, tactile_geometry);
  }
  bool has_robot() const { return !robot.joint_names.empty(); }
};

/// A run folder's run.json, read once.
struct RecordedRun {
  std::string dir;
  std::string path;  ///< dir/run.json, for messages
  std::string kind;  ///< "estimator" or "policy"
  std::string status;
  RunDataRecord data;
  Json json;  ///< the whole record, as bundles keep it for provenance
};

/// Error naming the folder when it has no run.json, or the file and field when a recorded
/// value is malformed.
RecordedRun read_recorded_run(const std::string& run_dir);

}  // namespace craft
