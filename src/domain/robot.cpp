#include "domain/robot.h"

#include <algorithm>
#include <set>

#include "core/error.h"
#include "core/text.h"

namespace craft {

namespace {

[[noreturn]] void refuse(const std::string& source, const std::string& field,
                         const std::string& expected, const std::string& found) {
  throw Error((source.empty() ? "" : source + ": ") + field + ": expected " + expected +
              ", found " + found);
}

void check_names(const std::vector<std::string>& names, const std::string& source,
                 const std::string& field) {
  const std::set<std::string> unique(names.begin(), names.end());
  if (unique.size() != names.size() || unique.count("")) {
    refuse(source, field, "distinct, non-empty names", "\"" + join(names, "\", \"") + "\"");
  }
}

}  // namespace

void RobotCamera::validate(const std::string& source) const {
  if (name.empty()) refuse(source, "robot.cameras", "camera names", "\"\"");
  if (height < 1 || width < 1) {
    refuse(source, "robot.cameras." + name, "a frame size of at least 1x1 px",
           std::to_string(height) + "x" + std::to_string(width));
  }
}

std::string RobotCamera::text() const {
  return name + " " + std::to_string(height) + "x" + std::to_string(width);
}

void RobotDescription::validate(const std::string& source) const {
  check_names(joint_names, source, "robot.joint_names");
  check_names(action_names, source, "robot.action_names");
  std::vector<std::string> names;
  for (const RobotCamera& c : cameras) {
    c.validate(source);
    names.push_back(c.name);
  }
  check_names(names, source, "robot.cameras");
}

std::vector<std::string> RobotDescription::camera_names() const {
  std::vector<std::string> names;
  for (const RobotCamera& c : cameras) names.push_back(c.name);
  return names;
}

const RobotCamera* RobotDescription::camera(const std::string& name) const {
  const auto it = std::find_if(cameras.begin(), cameras.end(),
                               [&](const RobotCamera& c) { return c.name == name; });
  return it == cameras.end() ? nullptr : &*it;
}

std::string RobotDescription::text() const {
  std::string out = std::to_string(joints()) + (joints() == 1 ? " joint" : " joints");
  if (!joint_names.empty()) out += " (" + names_text(joint_names) + ")";
  out += ", " + std::to_string(action_dim()) + (action_dim() == 1 ? " action" : " actions");
  if (action_names == joint_names) {
    out += action_names.empty() ? "" : " (the joints)";
  } else if (!action_names.empty()) {
    out += " (" + names_text(action_names) + ")";
  }
  std::vector<std::string> items;
  for (const RobotCamera& c : cameras) items.push_back(c.text());
  return out + "; cameras " + (items.empty() ? "none" : join(items));
}

void widen_command_ranges(std::vector<CommandRange>& into, const std::vector<CommandRange>& more) {
  if (into.empty()) {
    into = more;
    return;
  }
  CRAFT_DEMAND(into.size() == more.size(), "widen_command_ranges: the same command entries");
  for (size_t i = 0; i < into.size(); ++i) {
    CRAFT_DEMAND(into[i].name == more[i].name, "widen_command_ranges: the same command entries");
    into[i].lower = std::min(into[i].lower, more[i].lower);
    into[i].upper = std::max(into[i].upper, more[i].upper);
    into[i].max_step = std::max(into[i].max_step, more[i].max_step);
  }
}

const std::vector<std::string>& paper_robot_joint_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const char* side : {"left", "right"}) {
      for (int j = 1; j <= 7; ++j) n.push_back(std::string(side) + "_j" + std::to_string(j));
      n.push_back(std::string(side) + "_gripper");
    }
    return n;
  }();
  return names;
}

std::vector<std::string> default_names(int64_t count, const std::string& prefix) {
  std::vector<std::string> names;
  for (int64_t i = 0; i < count; ++i) names.push_back(prefix + "_" + std::to_string(i));
  return names;
}

std::vector<std::string> resolved_action_names(const std::vector<std::string>& given,
                                               int64_t action_dim,
                                               const std::vector<std::string>& joint_names) {
  if (!given.empty()) return given;
  if (static_cast<int64_t>(joint_names.size()) == action_dim) return joint_names;
  return default_names(action_dim, "action");
}

std::string names_text(const std::vector<std::string>& names) {
  if (names.size() <= 8) return join(names);
  return join({names.begin(), names.begin() + 3}) + ", ..., " +
         join({names.end() - 3, names.end()});
}

std::vector<int64_t> indices_of_names(const std::vector<std::string>& wanted,
                                      const std::vector<std::string>& names,
                                      const std::string& source, const std::string& field,
                                      const std::string& whose) {
  std::vector<int64_t> indices;
  for (const std::string& name : wanted) {
    const auto it = std::find(names.begin(), names.end(), name);
    if (it == names.end()) {
      refuse(source, field, "names of " + whose + " (" + names_text(names) + ")",
             "'" + name + "'" + did_you_mean(name, names));
    }
    indices.push_back(it - names.begin());
  }
  return indices;
}

}  // namespace craft
