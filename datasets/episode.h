#pragma once
// Episode files: one HDF5 file per episode, a superset of ACT/ALOHA's layout
// (docs/episode-format.md). The in-memory Episode and its checks are domain/episode.h.
//
// A plain ACT/ALOHA file (no craft_format attribute, no tactile, no labels) reads as an
// Episode with craft_format == 0, for the vision and proprioception uses.

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/config.h"
#include "domain/episode.h"

namespace craft::datasets {

using craft::to_json;  // the field-table to_json beside this namespace's own

struct EpisodeWriteOptions {
  int image_gzip_level = 1;  ///< 0 = no compression; images are chunked one frame per chunk
};

/// Validates, then writes atomically (temp file, then rename). Error lists every problem.
void write_episode(const std::string& path, const Episode& episode,
                   const EpisodeWriteOptions& options = {});

struct EpisodeSummary;

struct EpisodeReadOptions {
  bool images = true;                ///< false: leave Episode::images empty (fast)
  std::vector<std::string> cameras;  ///< which cameras to read; empty = all
};

/// Reads and validates; Error lists every problem found in the file. `summary`, when given,
/// receives what inspect_episode() reports of the file (its robot with every camera's size even
/// when the frames are not read).
Episode read_episode(const std::string& path, const EpisodeReadOptions& options = {},
                     EpisodeSummary* summary = nullptr);

/// What `craft inspect` shows of one file. Never throws for bad content: problems are listed.
struct EpisodeSummary {
  std::string path;
  std::vector<EpisodeProblem> problems;
  bool sim = false;
  int craft_format = 0;
  double control_rate_hz = kDefaultControlRateHz;
  double tactile_rate_hz = 0.0;
  std::string torque_condition;
  std::string task;
  std::string labels_source;  ///< Episode::labels_source
  std::string outcome;        ///< Episode::outcome
  int64_t num_steps = 0;
  int64_t qpos_dim = 0;
  int64_t action_dim = 0;
  /// Its joints and actions (named as the file names them, joint_0, ... where it does not) and
  /// its cameras with their frame sizes; of a valid file.
  RobotDescription robot;
  std::vector<int64_t> tactile_shape;               ///< as stored: [N, S, M] or [N, S, M, 3]
  std::optional<TactileGeometry> tactile_geometry;  ///< a valid file's, when it has tactile
  int64_t num_tactile_samples = 0;
  bool has_timestamps = false;
  bool has_labels = false;
  /// A recording whose recorder has not closed it (stopped, or still recording).
  bool unfinished = false;
  std::array<int64_t, kNumAffordances> label_counts{};
  double duration_s() const { return static_cast<double>(num_steps) / control_rate_hz; }
  bool valid() const { return problems.empty(); }
  /// The members `craft inspect --json` writes as they are (datasets/inspect_report.h adds the
  /// problems, cameras, labels and what derives from the rest).
  template <class V>
  void fields(V& v) {
    v("path", path);
    v("sim", sim);
    v("num_steps", num_steps);
    v("control_rate_hz", control_rate_hz);
    v("tactile_rate_hz", tactile_rate_hz);
    v("tactile_shape", tactile_shape);
    v("num_tactile_samples", num_tactile_samples);
    v("has_timestamps", has_timestamps);
    v("qpos_dim", qpos_dim);
    v("action_dim", action_dim);
    v("torque_condition", torque_condition);
    v("task", task);
    v("labels_source", labels_source);
    v("outcome", outcome);
    v("unfinished", unfinished);
  }
};

/// What `craft inspect --recover` kept of an unfinished recording.
struct RecoveryReport {
  std::string path;
  int64_t steps_kept = 0;     ///< complete control steps (every stream of the step written)
  int64_t steps_found = 0;    ///< rows of the longest per-step stream
  int64_t tactile_kept = 0;   ///< tactile samples up to the last kept step's time
  int64_t tactile_found = 0;  ///< tactile samples in the file
  double kept_s = 0.0;        ///< the kept steps' span
};

/// Closes an unfinished recording (its recorder stopped before closing it) at its last complete
/// control step, rewriting `path` atomically as a valid episode without labels. Error when the
/// file is a closed one or keeps no complete step; EpisodeError when what it keeps is invalid.
RecoveryReport recover_episode(const std::string& path);

/// One episode of `craft inspect --json` (datasets/inspect_report.cpp).
Json to_json(const EpisodeSummary& summary);

EpisodeSummary inspect_episode(const std::string& path);

/// Episodes that share one tactile geometry (the same counts and layout; names are labels).
struct TactileGeometryGroup {
  TactileGeometry geometry;
  std::vector<std::string> files;
};

/// The files grouped by geometry, in the order each geometry first appears.
std::vector<TactileGeometryGroup> group_by_tactile_geometry(
    const std::vector<std::pair<std::string, TactileGeometry>>& files);

/// Error "<dataset>: mixed tactile geometries ..." naming each geometry and its files, unless
/// the files share one; the shared geometry otherwise.
TactileGeometry require_one_tactile_geometry(
    const std::string& dataset, const std::vector<std::pair<std::string, TactileGeometry>>& files);

/// Episodes of one robot: the same joints, actions and cameras.
struct RobotGroup {
  RobotDescription robot;
  std::vector<std::string> files;
};

/// The files grouped by robot, in the order each robot first appears.
std::vector<RobotGroup> group_by_robot(
    const std::vector<std::pair<std::string, RobotDescription>>& files);

/// Error "<dataset>: expected one robot in the dataset, found N: ..." naming each robot and its
/// files, unless the files share one; the shared robot otherwise.
RobotDescription require_one_robot(
    const std::string& dataset, const std::vector<std::pair<std::string, RobotDescription>>& files);

/// What each command entry did over the episodes `files` (read without their frames), widened
/// episode by episode (episode_command_ranges).
std::vector<CommandRange> dataset_command_ranges(const std::vector<std::string>& files);

/// The robot of the valid episodes among `files` (read without their frames): Error for mixed
/// robots (require_one_robot) or when none is valid.
RobotDescription dataset_robot(const std::vector<std::string>& files);

/// The episode files of a dataset folder (*.hdf5 and *.h5), sorted by name; a single file
/// path gives itself. Error when the path does not exist or the folder has none.
std::vector<std::string> list_episode_files(const std::string& path);

}  // namespace craft::datasets
