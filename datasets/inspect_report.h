#pragma once
// The dataset summary `craft inspect` prints: per-episode facts rolled up into counts,
// durations, rates, the robot, tactile shapes, label counts and torque conditions.

#include <map>
#include <string>
#include <vector>

#include "core/config.h"
#include "datasets/episode.h"

namespace craft::datasets {

using craft::to_json;  // the field-table to_json beside this namespace's own

struct DatasetReport {
  std::string path;
  std::vector<EpisodeSummary> episodes;
  int64_t num_valid = 0;
  int64_t num_invalid = 0;
  int64_t total_steps = 0;
  double total_duration_s = 0.0;
  double min_duration_s = 0.0;
  double max_duration_s = 0.0;
  std::map<std::string, int64_t> formats;         ///< "craft v1" / "ACT/ALOHA" -> episodes
  std::map<double, int64_t> control_rates_hz;     ///< rate -> episodes
  std::map<double, int64_t> tactile_rates_hz;     ///< rate -> episodes with tactile
  std::map<std::string, int64_t> tactile_shapes;  ///< "[N, 2, 5]" form -> episodes
  /// One group per tactile geometry; more than one is a dataset training refuses.
  std::vector<TactileGeometryGroup> tactile_geometries;
  /// One group per robot (joints, actions, cameras); more than one is a dataset training refuses.
  std::vector<RobotGroup> robots;
  std::array<int64_t, kNumAffordances> label_counts{};
  int64_t episodes_with_labels = 0;
  /// How labels were made (EpisodeSummary::labels_source, "" = not said) -> episodes.
  std::map<std::string, int64_t> labels_sources;
  std::map<std::string, int64_t> torque_conditions;  ///< condition ("unspecified") -> episodes
  std::map<std::string, int64_t> outcomes;  ///< recorded outcome (success, failure) -> episodes
  /// The members `craft inspect --json` writes as they are; to_json adds the rest.
  template <class V>
  void fields(V& v) {
    v("path", path);
    v("num_valid", num_valid);
    v("num_invalid", num_invalid);
    v("total_steps", total_steps);
    v("total_duration_s", total_duration_s);
    v("min_duration_s", min_duration_s);
    v("max_duration_s", max_duration_s);
    v("formats", formats);
    v("tactile_shapes", tactile_shapes);
    v("episodes_with_labels", episodes_with_labels);
    v("labels_sources", labels_sources);
    v("torque_conditions", torque_conditions);
    v("outcomes", outcomes);
  }
};

DatasetReport summarize_dataset(const std::string& path, std::vector<EpisodeSummary> episodes);
std::string dataset_report_text(const DatasetReport& report);
/// `craft inspect --json`.
Json to_json(const DatasetReport& report);

}  // namespace craft::datasets
