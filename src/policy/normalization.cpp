#include "policy/normalization.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace craft::policy {

StatsAccumulator::StatsAccumulator(int64_t width)
    : width_(width), mean_(static_cast<size_t>(width), 0.0), m2_(static_cast<size_t>(width), 0.0) {}

void StatsAccumulator::add(const float* data, int64_t rows) {
  for (int64_t r = 0; r < rows; ++r) {
    ++count_;
    const double n = static_cast<double>(count_);
    for (int64_t j = 0; j < width_; ++j) {
      const double x = data[r * width_ + j];
      const double delta = x - mean_[j];
      mean_[j] += delta / n;
      m2_[j] += delta * (x - mean_[j]);
    }
  }
}

FeatureStats StatsAccumulator::finish(const std::string& what) const {
  if (count_ < 2) {
    throw Error(what + ": expected at least 2 frames for normalisation statistics, found " +
                std::to_string(count_));
  }
  FeatureStats out;
  out.mean = mean_;
  out.std.resize(mean_.size());
  for (size_t j = 0; j < mean_.size(); ++j) {
    out.std[j] = std::max(kMinStd, std::sqrt(m2_[j] / static_cast<double>(count_ - 1)));
  }
  return out;
}

Json to_json(const FeatureStats& stats) {
  return {{"mean", stats.mean}, {"std", stats.std}};
}

Json to_json(const NormStats& stats) {
  return {{"qpos", to_json(stats.qpos)},
          {"qvel", to_json(stats.qvel)},
          {"action", to_json(stats.action)},
          {"sa", to_json(stats.sa)}};
}

namespace {

FeatureStats feature_from_json(JsonFields f) {
  FeatureStats s;
  f.get("mean", s.mean);
  f.get("std", s.std);
  f.finish();
  if (s.mean.size() != s.std.size()) {
    config_value_error(f.source(), f.path_of("std"),
                       std::to_string(s.mean.size()) + " values (as mean)",
                       std::to_string(s.std.size()));
  }
  for (double v : s.std) {
    if (!(v > 0.0)) config_value_error(f.source(), f.path_of("std"), "> 0", std::to_string(v));
  }
  return s;
}

}  // namespace

NormStats norm_stats_from_json(const Json& json, const std::string& source) {
  JsonFields f(json, "stats", source);
  NormStats s;
  s.qpos = feature_from_json(f.object("qpos"));
  s.qvel = feature_from_json(f.object("qvel"));
  s.action = feature_from_json(f.object("action"));
  s.sa = feature_from_json(f.object("sa"));
  f.finish();
  return s;
}

void resize_rgb(const uint8_t* src, int64_t h0, int64_t w0, uint8_t* dst, int64_t h, int64_t w,
                const models::ImageCrop& crop) {
  CRAFT_DEMAND(h0 > 0 && w0 > 0 && h > 0 && w > 0, "resize_rgb: empty image");
  const auto edge = [](double fraction, int64_t size) {
    return static_cast<int>(std::clamp<int64_t>(std::llround(fraction * size), 0, size));
  };
  const int y0 = edge(crop.top, h0), y1 = edge(crop.bottom, h0);
  const int x0 = edge(crop.left, w0), x1 = edge(crop.right, w0);
  CRAFT_DEMAND(y1 > y0 && x1 > x0, "resize_rgb: the crop holds no pixel");
  const cv::Mat frame(static_cast<int>(h0), static_cast<int>(w0), CV_8UC3,
                      const_cast<uint8_t*>(src));
  const cv::Mat in = frame(cv::Rect(x0, y0, x1 - x0, y1 - y0));
  cv::Mat out(static_cast<int>(h), static_cast<int>(w), CV_8UC3, dst);
  if (in.rows == h && in.cols == w) {
    in.copyTo(out);
  } else {
    const int method = (h < in.rows && w < in.cols) ? cv::INTER_AREA : cv::INTER_LINEAR;
    cv::resize(in, out, out.size(), 0, 0, method);
  }
  CRAFT_DEMAND(out.data == dst, "resize_rgb: OpenCV reallocated the output");
}

}  // namespace craft::policy
