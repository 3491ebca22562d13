#pragma once
// A training run's folder, as its readers (the estimator at inference, export, eval) and its
// writer (train/run_folder.h) name its files.

#include <string>

namespace craft {

inline constexpr const char* kRunConfigFile = "config.json";  ///< the resolved config
inline constexpr const char* kRunInfoFile = "run.json";       ///< seed, threads, versions, timing
inline constexpr const char* kRunSplitFile = "split.json";
inline constexpr const char* kRunMetricsFile = "metrics.jsonl";
inline constexpr const char* kRunLastCheckpoint = "last.pt";
inline constexpr const char* kRunBestCheckpoint = "best.pt";
/// run.json's record of the skin a run trained on (TactileGeometry's fields); a run from
/// before skins were data has none, and trained on the paper's.
inline constexpr const char* kRunTactileGeometryKey = "tactile_geometry";

/// "<dir>/<name>".
inline std::string run_file(const std::string& dir, const std::string& name) {
  return dir.empty() || dir.back() == '/' ? dir + name : dir + "/" + name;
}

}  // namespace craft
