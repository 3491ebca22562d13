#pragma once
// Classification scores shared by every classifier evaluation: confusion matrix (rows =
// truth, columns = prediction), accuracy, per-label precision and recall, and their
// renderings (a text table laid out like the paper's Table 1, and a PNG heat map).

#include <cstdint>
#include <string>
#include <vector>

#include "core/config.h"

namespace craft::train {

struct ConfusionMatrix {
  std::vector<std::string> labels;
  std::vector<std::vector<int64_t>> counts;  ///< [truth][prediction]

  explicit ConfusionMatrix(std::vector<std::string> label_names = {});
  void add(int truth, int prediction);
  int64_t total() const;
  double accuracy() const;
  /// Of the samples predicted `label`, the share that were `label`; 0 when none predicted.
  double precision(int label) const;
  /// Of the samples that were `label`, the share predicted `label`; 0 when none present.
  double recall(int label) const;
  /// The samples that were `label` (its row).
  int64_t samples_of(int label) const;
};

/// {"labels", "confusion", "accuracy", "precision": {label: ..}, "recall": {label: ..},
///  "num_samples"}.
Json classification_json(const ConfusionMatrix& matrix);

/// The matrix as a text table: "True \\ Predicted" header, one row per truth label, with the
/// overall accuracy and per-label recall and precision below.
std::string confusion_table_text(const ConfusionMatrix& matrix, const std::string& title);

/// Writes a heat map of the matrix (cell counts and row-normalised shading) atomically.
void write_confusion_png(const std::string& path, const ConfusionMatrix& matrix,
                         const std::string& title);

}  // namespace craft::train
