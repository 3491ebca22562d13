#include "datasets/inspect_report.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "core/fs.h"
#include "core/text.h"

namespace craft::datasets {

namespace {

std::string format_of(const EpisodeSummary& s) {
  return s.craft_format > 0 ? "craft v" + std::to_string(s.craft_format) : "ACT/ALOHA";
}

std::string tactile_form(const EpisodeSummary& s) {
  if (s.tactile_shape.empty()) return "none";
  std::vector<int64_t> form = s.tactile_shape;
  std::string text = "[N";
  for (size_t i = 1; i < form.size(); ++i) text += ", " + std::to_string(form[i]);
  return text + "]" + (form.size() == 4 ? " field vectors" : " magnitudes");
}

/// Rates within this share of their neighbour read as one: files that each carry their own mean
/// rate (timestamps with jitter) would otherwise list one rate per file.
constexpr double kRateTolerance = 0.05;

/// "10000", "833", "53.5", "50", "7.25": three significant digits or more, never an exponent.
std::string rate_number(double rate_hz) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.*f",
                rate_hz >= 100.0  ? 0
                : rate_hz >= 10.0 ? 1
                                  : 2,
                rate_hz);
  std::string text = buffer;
  if (text.find('.') != std::string::npos) {
    text.erase(text.find_last_not_of('0') + 1);
    if (text.back() == '.') text.pop_back();
  }
  return text;
}

std::string rate_text(double rate_hz) {
  return rate_number(rate_hz) + " Hz";
}

/// "53.5-57.2 Hz (751), 94.5-109 Hz (205)": the rates grouped with their neighbours.
std::string rate_groups_text(const std::map<double, int64_t>& rates) {
  std::vector<std::string> items;
  auto it = rates.begin();
  while (it != rates.end()) {
    const double low = it->first;
    double high = low;
    int64_t count = 0;
    for (; it != rates.end() && it->first <= high * (1.0 + kRateTolerance); ++it) {
      high = it->first;
      count += it->second;
    }
    const std::string range =
        high > low * (1.0 + 1e-9) ? rate_number(low) + "-" + rate_text(high) : rate_text(low);
    items.push_back(range + " (" + std::to_string(count) + ")");
  }
  return join(items);
}

Json geometry_json(const TactileGeometry& g) {
  return {{"sensors", g.sensors}, {"taxels", g.taxels},       {"axes", g.axes},
          {"names", g.names},     {"layout_mm", g.layout_mm}, {"text", g.text()}};
}

/// "  geometry   2 sensors (...) x 5 taxels, 1 axis (40)", one line per geometry.
std::string geometry_lines(const std::vector<TactileGeometryGroup>& groups) {
  std::string out;
  for (size_t i = 0; i < groups.size(); ++i) {
    const auto& g = groups[i];
    out += std::string(i ? "             " : "  geometry   ") + g.geometry.text() + " (" +
           std::to_string(g.files.size()) + ")";
    if (groups.size() > 1) {
      out += ": " + base_name(g.files.front()) + (g.files.size() > 1 ? ", ..." : "");
    }
    out += "\n";
  }
  if (groups.size() > 1) out += "             MIXED: training needs one geometry per dataset\n";
  return out;
}

/// "  robot      7 joints (...), 7 actions (the joints); cameras wrist 480x640 (40)", one line
/// per robot.
std::string robot_lines(const std::vector<RobotGroup>& groups) {
  std::string out;
  for (size_t i = 0; i < groups.size(); ++i) {
    const auto& g = groups[i];
    out += std::string(i ? "             " : "  robot      ") + g.robot.text() + " (" +
           std::to_string(g.files.size()) + ")";
    if (groups.size() > 1) {
      out += ": " + base_name(g.files.front()) + (g.files.size() > 1 ? ", ..." : "");
    }
    out += "\n";
  }
  if (groups.size() > 1) out += "             MIXED: training needs one robot per dataset\n";
  return out;
}

Json robot_json(const RobotDescription& robot) {
  Json j = write_fields(robot);
  j["text"] = robot.text();
  return j;
}

}  // namespace

DatasetReport summarize_dataset(const std::string& path, std::vector<EpisodeSummary> episodes) {
  DatasetReport r;
  r.path = path;
  r.episodes = std::move(episodes);
  bool first = true;
  std::vector<std::pair<std::string, TactileGeometry>> geometries;
  std::vector<std::pair<std::string, RobotDescription>> robots;
  for (const auto& s : r.episodes) {
    if (!s.valid()) {
      ++r.num_invalid;
      continue;
    }
    ++r.num_valid;
    r.total_steps += s.num_steps;
    const double d = s.duration_s();
    r.total_duration_s += d;
    r.min_duration_s = first ? d : std::min(r.min_duration_s, d);
    r.max_duration_s = first ? d : std::max(r.max_duration_s, d);
    first = false;
    ++r.formats[format_of(s)];
    ++r.control_rates_hz[s.control_rate_hz];
    if (s.num_tactile_samples > 0) ++r.tactile_rates_hz[s.tactile_rate_hz];
    robots.emplace_back(s.path, s.robot);
    ++r.tactile_shapes[tactile_form(s)];
    if (s.tactile_geometry) geometries.emplace_back(s.path, *s.tactile_geometry);
    if (s.has_labels) {
      ++r.episodes_with_labels;
      for (int k = 0; k < kNumAffordances; ++k) r.label_counts[k] += s.label_counts[k];
      ++r.labels_sources[s.labels_source];
    }
    ++r.torque_conditions[s.torque_condition.empty() ? "unspecified" : s.torque_condition];
    if (!s.outcome.empty()) ++r.outcomes[s.outcome];
  }
  r.tactile_geometries = group_by_tactile_geometry(geometries);
  r.robots = group_by_robot(robots);
  return r;
}

std::string dataset_report_text(const DatasetReport& r) {
  std::ostringstream out;
  char line[256];
  out << r.path << ": " << r.episodes.size() << " episode file"
      << (r.episodes.size() == 1 ? "" : "s") << ", " << r.num_valid << " valid, " << r.num_invalid
      << " invalid\n";
  if (r.num_valid > 0) {
    std::snprintf(line, sizeof line, "  duration   %s total, %.2f-%.2f s per episode, %lld steps\n",
                  format_duration(r.total_duration_s).c_str(), r.min_duration_s, r.max_duration_s,
                  static_cast<long long>(r.total_steps));
    out << line;
    std::vector<std::string> items;
    for (const auto& [name, n] : r.formats) items.push_back(name + " (" + std::to_string(n) + ")");
    out << "  format     " << join(items) << "\n";
    items.clear();
    out << "  control    " << rate_groups_text(r.control_rates_hz) << "\n";
    out << "  tactile    "
        << (r.tactile_rates_hz.empty() ? "none" : rate_groups_text(r.tactile_rates_hz));
    for (const auto& [form, n] : r.tactile_shapes) {
      if (form != "none" || r.tactile_shapes.size() > 1)
        items.push_back(form + " (" + std::to_string(n) + ")");
    }
    out << (items.empty() ? "" : "; " + join(items)) << "\n";
    out << geometry_lines(r.tactile_geometries);
    out << robot_lines(r.robots);
    if (r.episodes_with_labels > 0) {
      const int64_t total = r.label_counts[0] + r.label_counts[1] + r.label_counts[2];
      out << "  labels     ";
      for (int k = 0; k < kNumAffordances; ++k) {
        std::snprintf(
            line, sizeof line, "%s%s %lld (%.1f%%)", k ? ", " : "", affordance_name(k),
            static_cast<long long>(r.label_counts[k]),
            total ? 100.0 * static_cast<double>(r.label_counts[k]) / static_cast<double>(total)
                  : 0.0);
        out << line;
      }
      out << " in " << r.episodes_with_labels << " episodes\n";
      const bool said = r.labels_sources.size() > 1 || !r.labels_sources.count("");
      for (const auto& [source, n] : r.labels_sources) {
        if (said)
          out << "             made by " << (source.empty() ? "-" : source) << " (" << n << ")\n";
      }
    } else {
      out << "  labels     none\n";
    }
    items.clear();
    for (const auto& [name, n] : r.torque_conditions)
      items.push_back(name + " (" + std::to_string(n) + ")");
    out << "  torque     " << join(items) << "\n";
  }
  if (!r.outcomes.empty()) {
    std::vector<std::string> outcomes;
    for (const auto& [name, n] : r.outcomes) {
      outcomes.push_back(name + " (" + std::to_string(n) + ")");
    }
    out << "  outcome    " << join(outcomes) << "\n";
  }
  if (r.episodes.size() > 1 || r.num_invalid > 0) {
    out << "  episodes:\n";
    for (const auto& s : r.episodes) {
      const std::string name = std::filesystem::path(s.path).filename().string();
      if (s.unfinished) {
        out << "    " << name << "  UNFINISHED recording (craft inspect --recover)\n";
        continue;
      }
      if (!s.valid()) {
        out << "    " << name << "  INVALID (" << s.problems.size() << " problem"
            << (s.problems.size() == 1 ? "" : "s") << ")\n";
        continue;
      }
      std::snprintf(line, sizeof line, "    %s  %6.2f s  %5lld steps  %-12s", name.c_str(),
                    s.duration_s(), static_cast<long long>(s.num_steps),
                    s.torque_condition.empty() ? "-" : s.torque_condition.c_str());
      out << line;
      if (s.has_labels) {
        out << "  labels " << s.label_counts[0] << "/" << s.label_counts[1] << "/"
            << s.label_counts[2];
      }
      out << "\n";
    }
  }
  return out.str();
}

Json to_json(const EpisodeSummary& s) {
  Json problems = Json::array();
  for (const auto& p : s.problems) {
    problems.push_back({{"object", p.object}, {"expected", p.expected}, {"found", p.found}});
  }
  Json j = write_fields(s);
  j["valid"] = s.valid();
  j["problems"] = problems;
  j["format"] = format_of(s);
  j["duration_s"] = s.duration_s();
  j["robot"] = s.valid() ? robot_json(s.robot) : Json();
  j["labels"] = s.has_labels ? Json(counts_by_affordance(s.label_counts)) : Json();
  j["tactile_geometry"] = s.tactile_geometry ? geometry_json(*s.tactile_geometry) : Json();
  return j;
}

Json to_json(const DatasetReport& r) {
  Json control = Json::object(), tactile = Json::object();
  for (const auto& [hz, n] : r.control_rates_hz) control[rate_text(hz)] = n;
  for (const auto& [hz, n] : r.tactile_rates_hz) tactile[rate_text(hz)] = n;
  Json episodes = Json::array();
  for (const auto& s : r.episodes) episodes.push_back(to_json(s));
  Json j = write_fields(r);
  j["num_episodes"] = r.episodes.size();
  j["control_rates"] = control;
  j["tactile_rates"] = tactile;
  j["label_counts"] = counts_by_affordance(r.label_counts);
  j["episodes"] = episodes;
  Json geometries = Json::array();
  for (const auto& g : r.tactile_geometries) {
    Json entry = geometry_json(g.geometry);
    entry["files"] = g.files;
    geometries.push_back(entry);
  }
  j["tactile_geometries"] = geometries;
  Json robots = Json::array();
  for (const auto& g : r.robots) {
    Json entry = robot_json(g.robot);
    entry["files"] = g.files;
    robots.push_back(entry);
  }
  j["robots"] = robots;
  Json cameras = Json::object();  // name -> "HxW", or "mixed" when the files differ
  for (const auto& s : r.episodes) {
    for (const RobotCamera& c : s.robot.cameras) {
      const std::string size = std::to_string(c.height) + "x" + std::to_string(c.width);
      if (!cameras.contains(c.name)) cameras[c.name] = size;
      if (cameras[c.name] != size) cameras[c.name] = "mixed";
    }
  }
  j["cameras"] = cameras;
  return j;
}

}  // namespace craft::datasets
