#include "rollout/success_chart.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "core/config.h"
#include "core/error.h"
#include "core/text.h"
#include "rollout/perception_scores.h"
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

namespace {

/// One "LABEL=PATH/summary.json" spec, read.
struct LabelledSummary {
  std::string label, path;
  Json summary;
};

LabelledSummary read_spec(const std::string& spec, std::initializer_list<const char*> keys) {
  const auto eq = spec.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == spec.size()) {
    throw OptionError("summary", "expected LABEL=PATH/summary.json, found '" + spec + "'");
  }
  LabelledSummary s{spec.substr(0, eq), spec.substr(eq + 1), {}};
  s.summary = load_json_file(s.path);
  for (const char* key : keys) {
    if (!s.summary.contains(key)) {
      throw Error(s.path + ": " + key + ": expected a closed-loop rollout summary, found " +
                  "no such field");
    }
  }
  return s;
}

/// "sufficient torque" or "insufficient torque, no recovery".
std::string condition(const Json& summary) {
  std::string text = summary["torque"].get<std::string>() + " torque";
  if (!summary.value("recovery", true)) text += ", no recovery";
  return text;
}

/// summary["perception"][which]["counts"]: steps by [truth][estimate].
Confusion confusion_counts(const LabelledSummary& s, const char* which) {
  try {
    return s.summary["perception"][which]["counts"].get<Confusion>();
  } catch (const Json::exception&) {
    throw Error(s.path + ": perception." + which + ".counts: expected " +
                std::to_string(kNumAffordances) + " x " + std::to_string(kNumAffordances) +
                " step counts, found " + s.summary["perception"].value(which, Json()).dump());
  }
}

double share(int64_t part, int64_t whole) {
  return whole > 0 ? static_cast<double>(part) / static_cast<double>(whole) : 0.0;
}

}  // namespace

std::vector<ChartBar> success_bars_from_summaries(const std::vector<std::string>& specs) {
  std::vector<ChartBar> bars;
  for (const auto& spec : specs) {
    const LabelledSummary s = read_spec(spec, {"torque", "success_rate", "num_rollouts"});
    ChartBar bar{s.label, condition(s.summary), s.summary["success_rate"].get<double>(),
                 s.summary["num_rollouts"].get<int64_t>()};
    // Seed sets of one policy and condition pool into one bar; drawn apart they would overlap.
    const auto same = std::find_if(bars.begin(), bars.end(), [&](const ChartBar& b) {
      return b.group == bar.group && b.series == bar.series;
    });
    if (same == bars.end()) {
      bars.push_back(bar);
      continue;
    }
    const int64_t rollouts = same->rollouts + bar.rollouts;
    same->fraction = (same->fraction * static_cast<double>(same->rollouts) +
                      bar.fraction * static_cast<double>(bar.rollouts)) /
                     static_cast<double>(std::max<int64_t>(rollouts, 1));
    same->rollouts = rollouts;
  }
  return bars;
}

std::vector<ChartBar> perception_bars_from_summaries(const std::vector<std::string>& specs) {
  struct Pooled {
    std::string group;
    PerceptionScores scores;
    int64_t rollouts = 0;
  };
  std::vector<Pooled> pooled;
  for (const auto& spec : specs) {
    const LabelledSummary s = read_spec(spec, {"torque", "num_rollouts", "perception"});
    const std::string group = s.label + "\n" + condition(s.summary);
    auto it = std::find_if(pooled.begin(), pooled.end(),
                           [&](const Pooled& p) { return p.group == group; });
    if (it == pooled.end()) it = pooled.insert(pooled.end(), Pooled{group, {}, 0});
    PerceptionScores read;
    read.confirmed = confusion_counts(s, "confirmed");
    read.raw = confusion_counts(s, "raw");
    read.scored_s = s.summary["perception"].value("scored_s", 0.0);
    read.false_failure_s = s.summary["perception"].value("false_failure_s", 0.0);
    it->scores.add(read);
    it->rollouts += s.summary["num_rollouts"].get<int64_t>();
  }
  const auto f = static_cast<size_t>(Affordance::kFailure);
  std::vector<ChartBar> bars;
  for (const Pooled& p : pooled) {
    const PerceptionScores& c = p.scores;
    const auto drawn = [](double v) { return std::isnan(v) ? 0.0 : v; };  // no steps scored
    bars.push_back({p.group, "z accuracy", drawn(c.confirmed_accuracy()), p.rollouts});
    bars.push_back({p.group, "raw argmax accuracy", drawn(c.raw_accuracy()), p.rollouts});
    int64_t failing = 0;
    for (int64_t n : c.confirmed[f]) failing += n;
    if (failing > 0) {
      bars.push_back(
          {p.group, "failure recall of z", share(c.confirmed[f][f], failing), p.rollouts});
    }
    bars.push_back({p.group, "time z says failure, truth not",
                    c.scored_s > 0 ? c.false_failure_s / c.scored_s : 0.0, p.rollouts});
  }
  // Series in this order in every chart, also when the first group has no failure recall.
  const std::vector<std::string> order = {"z accuracy", "raw argmax accuracy",
                                          "failure recall of z", "time z says failure, truth not"};
  const auto rank = [&](const ChartBar& b) {
    return std::find(order.begin(), order.end(), b.series) - order.begin();
  };
  std::stable_sort(bars.begin(), bars.end(),
                   [&](const ChartBar& a, const ChartBar& b) { return rank(a) < rank(b); });
  return bars;
}

void render_bar_chart(const std::vector<ChartBar>& bars, const std::string& title,
                      const std::string& y_label, const std::string& path) {
  if (bars.empty()) throw OptionError("summary", "expected at least one summary, found none");
  std::vector<std::string> groups, series;
  for (const auto& b : bars) {
    index_of(groups, b.group);
    index_of(series, b.series);
  }
  // A group's label may have several lines ("LABEL\ncondition"); its widest line widens the group.
  int label_lines = 1, label_w = 0;
  for (const auto& g : groups) {
    const auto lines = split(g, '\n');
    label_lines = std::max(label_lines, static_cast<int>(lines.size()));
    for (const auto& line : lines) label_w = std::max(label_w, text_width(line, 0.45));
  }
  const int left = 80, top = 60, plot_h = 320, bar_w = 46, bar_gap = 8, group_gap = 50;
  const int group_w =
      std::max(static_cast<int>(series.size()) * (bar_w + bar_gap) - bar_gap, label_w - 30);
  const int plot_w = static_cast<int>(groups.size()) * (group_w + group_gap) + group_gap;
  const int labels_h = 18 * (label_lines - 1);
  const int legend_h = 30 * static_cast<int>(series.size());
  const int width = std::max(left + std::max(plot_w, 420) + 40, left + text_width(title, 0.6) + 20);
  cv::Mat canvas(top + plot_h + 60 + labels_h + legend_h, width, CV_8UC3, kWhite);
  text(canvas, title, {left, 30}, 0.6);
  const cv::Rect plot(left, top, plot_w, plot_h);
  for (int pct = 0; pct <= 100; pct += 20) {
    const int y = plot.y + plot.height - plot.height * pct / 100;
    cv::line(canvas, {plot.x, y}, {plot.x + plot.width, y}, kGrid, 1);
    text_aligned(canvas, std::to_string(pct) + "%", {plot.x - 8, y}, 1, 0.4);
  }
  cv::rectangle(canvas, plot, kInk, 1);
  text(canvas, y_label, {8, top - 12}, 0.42);
  for (const auto& b : bars) {
    const auto g = static_cast<int>(index_of(groups, b.group));
    const auto s = static_cast<int>(index_of(series, b.series));
    const int x = plot.x + group_gap + g * (group_w + group_gap) + s * (bar_w + bar_gap);
    const int h = static_cast<int>(std::lround(std::clamp(b.fraction, 0.0, 1.0) * plot_h));
    const cv::Rect r(x, plot.y + plot.height - h, bar_w, std::max(h, 1));
    cv::rectangle(canvas, r, kSeriesColors[s % 4], cv::FILLED);
    text_aligned(canvas, fmt(100.0 * b.fraction, b.fraction < 0.1 ? "%.1f" : "%.0f") + "%",
                 {x + bar_w / 2, r.y - 18}, 0, 0.4);
    text_aligned(canvas, "n=" + std::to_string(b.rollouts), {x + bar_w / 2, r.y - 5}, 0, 0.34);
  }
  for (size_t g = 0; g < groups.size(); ++g) {
    const int x = plot.x + group_gap + static_cast<int>(g) * (group_w + group_gap) + group_w / 2;
    const auto lines = split(groups[g], '\n');
    for (size_t l = 0; l < lines.size(); ++l) {
      text_aligned(canvas, lines[l], {x, plot.y + plot.height + 18 + 18 * static_cast<int>(l)},
                   0, 0.45);
    }
  }
  for (size_t s = 0; s < series.size(); ++s) {
    const int y = plot.y + plot.height + 44 + labels_h + 30 * static_cast<int>(s);
    cv::rectangle(canvas, cv::Rect(left, y, 16, 16), kSeriesColors[s % 4], cv::FILLED);
    text(canvas, series[s], {left + 24, y + 13}, 0.45);
  }
  save_png(path, canvas);
}

}  // namespace craft::rollout
