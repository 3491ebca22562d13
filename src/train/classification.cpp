#include "train/classification.h"

#include <algorithm>
#include <cstdio>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/fs.h"
#include "core/text.h"

namespace craft::train {

ConfusionMatrix::ConfusionMatrix(std::vector<std::string> label_names)
    : labels(std::move(label_names)),
      counts(labels.size(), std::vector<int64_t>(labels.size(), 0)) {}

void ConfusionMatrix::add(int truth, int prediction) {
  const int n = static_cast<int>(labels.size());
  CRAFT_DEMAND(truth >= 0 && truth < n && prediction >= 0 && prediction < n, "label out of range");
  ++counts[static_cast<size_t>(truth)][static_cast<size_t>(prediction)];
}

int64_t ConfusionMatrix::total() const {
  int64_t sum = 0;
  for (const auto& row : counts) {
    for (const int64_t c : row) sum += c;
  }
  return sum;
}

double ConfusionMatrix::accuracy() const {
  const int64_t n = total();
  if (n == 0) return 0.0;
  int64_t diagonal = 0;
  for (size_t i = 0; i < counts.size(); ++i) diagonal += counts[i][i];
  return static_cast<double>(diagonal) / static_cast<double>(n);
}

double ConfusionMatrix::precision(int label) const {
  const size_t l = static_cast<size_t>(label);
  int64_t predicted = 0;
  for (const auto& row : counts) predicted += row[l];
  return predicted == 0 ? 0.0 : static_cast<double>(counts[l][l]) / static_cast<double>(predicted);
}

int64_t ConfusionMatrix::samples_of(int label) const {
  int64_t present = 0;
  for (const int64_t c : counts[static_cast<size_t>(label)]) present += c;
  return present;
}

double ConfusionMatrix::recall(int label) const {
  const size_t l = static_cast<size_t>(label);
  const int64_t present = samples_of(label);
  return present == 0 ? 0.0 : static_cast<double>(counts[l][l]) / static_cast<double>(present);
}

Json classification_json(const ConfusionMatrix& matrix) {
  Json precision = Json::object();
  Json recall = Json::object();
  for (size_t i = 0; i < matrix.labels.size(); ++i) {
    precision[matrix.labels[i]] = matrix.precision(static_cast<int>(i));
    recall[matrix.labels[i]] = matrix.recall(static_cast<int>(i));
  }
  return {{"labels", matrix.labels}, {"confusion", matrix.counts}, {"accuracy", matrix.accuracy()},
          {"precision", precision},  {"recall", recall},           {"num_samples", matrix.total()}};
}

namespace {

// "; no samples of success, failure": an accuracy over fewer classes than the table shows
// must say so on its own line, or a one-class test set reads as a perfect estimator.
std::string empty_classes_text(const ConfusionMatrix& matrix) {
  std::vector<std::string> empty;
  for (size_t i = 0; i < matrix.labels.size(); ++i) {
    if (matrix.samples_of(static_cast<int>(i)) == 0) empty.push_back(matrix.labels[i]);
  }
  return empty.empty() ? "" : "; no samples of " + join(empty);
}

}  // namespace

std::string confusion_table_text(const ConfusionMatrix& matrix, const std::string& title) {
  size_t width = 9;
  for (const auto& label : matrix.labels) width = std::max(width, label.size() + 2);
  auto pad = [&](const std::string& text) {
    return text + std::string(width > text.size() ? width - text.size() : 1, ' ');
  };
  std::string out = title + "\n" + pad("True \\ Pred");
  for (const auto& label : matrix.labels) out += pad(label);
  out += "\n";
  for (size_t i = 0; i < matrix.labels.size(); ++i) {
    out += pad(matrix.labels[i]);
    for (size_t j = 0; j < matrix.labels.size(); ++j) {
      const std::string cell = std::to_string(matrix.counts[i][j]);
      out += pad(i == j ? "*" + cell + "*" : cell);
    }
    out += "\n";
  }
  char line[160];
  std::snprintf(line, sizeof line, "accuracy %s (%lld samples",
                percent_text(matrix.accuracy()).c_str(), static_cast<long long>(matrix.total()));
  out += line + empty_classes_text(matrix) + ")\n";
  for (size_t i = 0; i < matrix.labels.size(); ++i) {
    const int label = static_cast<int>(i);
    // A class without samples has no recall: "0.0%" would read as one missed every time.
    const std::string recall =
        matrix.samples_of(label) == 0 ? "- (no samples)" : percent_text(matrix.recall(label));
    std::snprintf(line, sizeof line, "  %-12s recall %s  precision %s\n", matrix.labels[i].c_str(),
                  recall.c_str(), percent_text(matrix.precision(label)).c_str());
    out += line;
  }
  return out;
}

void write_confusion_png(const std::string& path, const ConfusionMatrix& matrix,
                         const std::string& title) {
  const int n = static_cast<int>(matrix.labels.size());
  const int cell = 110;
  const int left = 130;
  const int top = 90;
  cv::Mat image(top + n * cell + 20, left + n * cell + 20, CV_8UC3, cv::Scalar(255, 255, 255));
  const auto font = cv::FONT_HERSHEY_SIMPLEX;
  cv::putText(image, title, {10, 25}, font, 0.6, {0, 0, 0}, 1, cv::LINE_AA);
  cv::putText(image, "predicted", {left + n * cell / 2 - 40, 50}, font, 0.5, {0, 0, 0}, 1,
              cv::LINE_AA);
  for (int i = 0; i < n; ++i) {
    int64_t row_total = 0;
    for (const int64_t c : matrix.counts[static_cast<size_t>(i)]) row_total += c;
    cv::putText(image, matrix.labels[static_cast<size_t>(i)], {5, top + i * cell + cell / 2}, font,
                0.45, {0, 0, 0}, 1, cv::LINE_AA);
    cv::putText(image, matrix.labels[static_cast<size_t>(i)], {left + i * cell + 5, top - 10}, font,
                0.45, {0, 0, 0}, 1, cv::LINE_AA);
    for (int j = 0; j < n; ++j) {
      const int64_t count = matrix.counts[static_cast<size_t>(i)][static_cast<size_t>(j)];
      const double share = row_total == 0 ? 0.0 : static_cast<double>(count) / row_total;
      // Blue shading by the row-normalised share: the diagonal reads as recall.
      const cv::Scalar colour(255, 255 - 200 * share, 255 - 220 * share);
      const cv::Rect box(left + j * cell, top + i * cell, cell - 2, cell - 2);
      cv::rectangle(image, box, colour, cv::FILLED);
      const cv::Scalar ink = share > 0.55 ? cv::Scalar(255, 255, 255) : cv::Scalar(0, 0, 0);
      cv::putText(image, std::to_string(count), {box.x + 30, box.y + cell / 2 + 8}, font, 0.8, ink,
                  2, cv::LINE_AA);
    }
  }
  std::vector<uchar> png;
  if (!cv::imencode(".png", image, png)) throw Error(path + ": cannot encode the PNG");
  write_file_atomic(path, std::string(png.begin(), png.end()));
}

}  // namespace craft::train
