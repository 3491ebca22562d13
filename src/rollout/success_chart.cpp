#include "rollout/success_chart.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "core/config.h"
#include "core/error.h"
#include "viz/plot.h"

namespace craft::rollout {

namespace {

using namespace viz;

template <typename T>
size_t index_of(std::vector<T>& values, const T& value) {
  const auto found = std::find(values.begin(), values.end(), value);
  if (found != values.end()) return static_cast<size_t>(found - values.begin());
  values.push_back(value);
  return values.size() - 1;
}

const cv::Scalar kSeriesColors[] = {cv::Scalar(80, 175, 60), cv::Scalar(60, 60, 220),
                                    cv::Scalar(205, 170, 110), cv::Scalar(40, 140, 245)};

}  // namespace

std::vector<SuccessBar> success_bars_from_summaries(const std::vector<std::string>& specs) {
  std::vector<SuccessBar> bars;
  for (const auto& spec : specs) {
    const auto eq = spec.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == spec.size()) {
      throw OptionError("summary", "expected LABEL=PATH/summary.json, found '" + spec + "'");
    }
    const std::string path = spec.substr(eq + 1);
    const Json summary = load_json_file(path);
    for (const char* key : {"torque", "success_rate", "num_rollouts"}) {
      if (!summary.contains(key)) {
        throw Error(path + ": " + key + ": expected a closed-loop rollout summary, found " +
                    "no such field");
      }
    }
    SuccessBar bar;
    bar.group = spec.substr(0, eq);
    bar.series = summary["torque"].get<std::string>() + " torque";
    if (!summary.value("recovery", true)) bar.series += ", no recovery";
    bar.success_rate = summary["success_rate"].get<double>();
    bar.rollouts = summary["num_rollouts"].get<int64_t>();
    // Seed sets of one policy and condition pool into one bar; drawn apart they would overlap.
    const auto same = std::find_if(bars.begin(), bars.end(), [&](const SuccessBar& b) {
      return b.group == bar.group && b.series == bar.series;
    });
    if (same == bars.end()) {
      bars.push_back(bar);
      continue;
    }
    const int64_t rollouts = same->rollouts + bar.rollouts;
    same->success_rate = (same->success_rate * static_cast<double>(same->rollouts) +
                          bar.success_rate * static_cast<double>(bar.rollouts)) /
                         static_cast<double>(std::max<int64_t>(rollouts, 1));
    same->rollouts = rollouts;
  }
  return bars;
}

void render_success_chart(const std::vector<SuccessBar>& bars, const std::string& title,
                          const std::string& path) {
  if (bars.empty()) throw OptionError("summary", "expected at least one summary, found none");
  std::vector<std::string> groups, series;
  for (const auto& b : bars) {
    index_of(groups, b.group);
    index_of(series, b.series);
  }
  const int left = 80, top = 60, plot_h = 320, bar_w = 46, bar_gap = 8, group_gap = 50;
  const int group_w = static_cast<int>(series.size()) * (bar_w + bar_gap) - bar_gap;
  const int plot_w = static_cast<int>(groups.size()) * (group_w + group_gap) + group_gap;
  const int legend_h = 30 * static_cast<int>(series.size());
  const int width = std::max(left + std::max(plot_w, 420) + 40, left + text_width(title, 0.6) + 20);
  cv::Mat canvas(top + plot_h + 60 + legend_h, width, CV_8UC3, kWhite);
  text(canvas, title, {left, 30}, 0.6);
  const cv::Rect plot(left, top, plot_w, plot_h);
  for (int pct = 0; pct <= 100; pct += 20) {
    const int y = plot.y + plot.height - plot.height * pct / 100;
    cv::line(canvas, {plot.x, y}, {plot.x + plot.width, y}, kGrid, 1);
    text_aligned(canvas, std::to_string(pct) + "%", {plot.x - 8, y}, 1, 0.4);
  }
  cv::rectangle(canvas, plot, kInk, 1);
  text(canvas, "task success", {8, top - 12}, 0.42);
  for (const auto& b : bars) {
    const auto g = static_cast<int>(index_of(groups, b.group));
    const auto s = static_cast<int>(index_of(series, b.series));
    const int x = plot.x + group_gap + g * (group_w + group_gap) + s * (bar_w + bar_gap);
    const int h = static_cast<int>(std::lround(std::clamp(b.success_rate, 0.0, 1.0) * plot_h));
    const cv::Rect r(x, plot.y + plot.height - h, bar_w, std::max(h, 1));
    cv::rectangle(canvas, r, kSeriesColors[s % 4], cv::FILLED);
    text_aligned(canvas, fmt(100.0 * b.success_rate, "%.0f") + "%", {x + bar_w / 2, r.y - 18}, 0,
                 0.4);
    text_aligned(canvas, "n=" + std::to_string(b.rollouts), {x + bar_w / 2, r.y - 5}, 0, 0.34);
  }
  for (size_t g = 0; g < groups.size(); ++g) {
    const int x = plot.x + group_gap + static_cast<int>(g) * (group_w + group_gap) + group_w / 2;
    text_aligned(canvas, groups[g], {x, plot.y + plot.height + 18}, 0, 0.45);
  }
  for (size_t s = 0; s < series.size(); ++s) {
    const int y = plot.y + plot.height + 44 + 30 * static_cast<int>(s);
    cv::rectangle(canvas, cv::Rect(left, y, 16, 16), kSeriesColors[s % 4], cv::FILLED);
    text(canvas, series[s], {left + 24, y + 13}, 0.45);
  }
  save_png(path, canvas);
}

}  // namespace craft::rollout
