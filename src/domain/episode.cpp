#include "domain/episode.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "core/text.h"

namespace craft {

namespace {

using namespace episode_paths;

std::string index_text(int64_t flat, const std::vector<int64_t>& shape) {
  std::vector<int64_t> index(shape.size());
  for (size_t i = shape.size(); i-- > 0;) {
    index[i] = shape[i] ? flat % shape[i] : 0;
    flat = shape[i] ? flat / shape[i] : 0;
  }
  return shape_string(index);
}

/// Adds a problem for the first non-finite value, if any.
template <typename T>
void check_finite(const std::vector<T>& data, const std::vector<int64_t>& shape, const char* object,
                  std::vector<EpisodeProblem>& problems) {
  for (size_t i = 0; i < data.size(); ++i) {
    if (!std::isfinite(static_cast<double>(data[i]))) {
      problems.push_back({object, "finite values",
                          number_text(static_cast<double>(data[i])) + " at " +
                              index_text(static_cast<int64_t>(i), shape)});
      return;
    }
  }
}

void check_increasing(const std::vector<double>& times, const char* object,
                      std::vector<EpisodeProblem>& problems) {
  for (size_t i = 1; i < times.size(); ++i) {
    if (!(times[i] > times[i - 1])) {
      problems.push_back({object, "strictly increasing times",
                          number_text(times[i]) + " s at [" + std::to_string(i) + "] after " +
                              number_text(times[i - 1]) + " s"});
      return;
    }
  }
}

double median_interval(const std::vector<double>& times) {
  std::vector<double> d;
  for (size_t i = 1; i < times.size(); ++i) d.push_back(times[i] - times[i - 1]);
  if (d.empty()) return 0.0;
  std::nth_element(d.begin(), d.begin() + static_cast<long>(d.size() / 2), d.end());
  return d[d.size() / 2];
}

/// Real sensors jitter, so a timestamped stream only has to agree with its declared rate to
/// within 25 % (median interval).
void check_rate_matches(const std::vector<double>& times, double rate_hz, const char* object,
                        const char* rate_name, std::vector<EpisodeProblem>& problems) {
  if (times.size() < 3 || !(rate_hz > 0)) return;
  const double measured_hz = 1.0 / median_interval(times);
  if (std::abs(measured_hz - rate_hz) > 0.25 * rate_hz) {
    problems.push_back({object,
                        std::string("a median rate within 25% of ") + rate_name + " = " +
                            number_text(rate_hz) + " Hz",
                        number_text(measured_hz) + " Hz"});
  }
}

}  // namespace

bool valid_rate_hz(double hz) {
  return std::isfinite(hz) && hz > 0;
}

namespace {

bool intact(const std::set<std::string>& broken, const std::string& object) {
  return broken.count(object) == 0;
}

void check_attributes(const Episode& ep, std::vector<EpisodeProblem>& problems) {
  if (ep.craft_format < 0 || ep.craft_format > kCraftFormatVersion) {
    problems.push_back(
        {"attribute craft_format",
         "1 to " + std::to_string(kCraftFormatVersion) + " (or absent for a plain ACT file)",
         std::to_string(ep.craft_format)});
  }
  if (!valid_rate_hz(ep.control_rate_hz)) {
    problems.push_back(
        {"attribute control_rate_hz", "a positive rate in Hz", number_text(ep.control_rate_hz)});
  }
  if (!ep.torque_condition.empty() && ep.torque_condition != "sufficient" &&
      ep.torque_condition != "insufficient") {
    problems.push_back({"attribute torque_condition", "\"sufficient\" or \"insufficient\"",
                        "\"" + ep.torque_condition + "\""});
  }
  if (!ep.outcome.empty() && ep.outcome != "success" && ep.outcome != "failure") {
    problems.push_back(
        {"attribute outcome", "\"success\" or \"failure\"", "\"" + ep.outcome + "\""});
  }
}

/// qpos, qvel, action and the camera frames: shapes, lengths (steps, or -1 where qpos's shape
/// gives none) and finite values.
void check_step_arrays(const Episode& ep, const std::set<std::string>& broken, bool qpos_shape_ok,
                       int64_t steps, std::vector<EpisodeProblem>& problems) {
  if (intact(broken, kQpos)) {
    if (!qpos_shape_ok) {
      problems.push_back({kQpos, "float32 [T, D] with T >= 1", shape_string(ep.qpos.shape)});
    } else {
      check_finite(ep.qpos.data, ep.qpos.shape, kQpos, problems);
    }
  }
  if (intact(broken, kQvel)) {
    if (ep.qvel.rank() != 2) {
      problems.push_back({kQvel, "float32 [T, D]", shape_string(ep.qvel.shape)});
    } else {
      if (steps >= 0 && ep.qvel.shape != ep.qpos.shape) {
        problems.push_back({kQvel, "the shape of /observations/qpos " + shape_string(ep.qpos.shape),
                            shape_string(ep.qvel.shape)});
      }
      check_finite(ep.qvel.data, ep.qvel.shape, kQvel, problems);
    }
  }
  if (intact(broken, kAction)) {
    if (ep.action.rank() != 2 || ep.action.dim(1) < 1) {
      problems.push_back({kAction, "float32 [T, A]", shape_string(ep.action.shape)});
    } else {
      if (steps >= 0 && ep.action.dim(0) != steps) {
        problems.push_back({kAction, std::to_string(steps) + " steps (as /observations/qpos)",
                            std::to_string(ep.action.dim(0)) + " steps"});
      }
      check_finite(ep.action.data, ep.action.shape, kAction, problems);
    }
  }
  for (const auto& [camera, frames] : ep.images) {
    const std::string object = std::string(kImages) + "/" + camera;
    if (!intact(broken, object)) continue;
    if (frames.rank() != 4 || frames.dim(3) != 3 || frames.dim(1) < 1 || frames.dim(2) < 1) {
      problems.push_back({object, "uint8 [T, H, W, 3] RGB", shape_string(frames.shape)});
    } else if (steps >= 0 && frames.dim(0) != steps) {
      problems.push_back({object, std::to_string(steps) + " frames (as /observations/qpos)",
                          std::to_string(frames.dim(0)) + " frames"});
    }
  }
}

/// The optional labels and control-step times.
void check_labels_times(const Episode& ep, const std::set<std::string>& broken, int64_t steps,
                        std::vector<EpisodeProblem>& problems) {
  if (intact(broken, kLabels) && !ep.labels.empty()) {
    if (steps >= 0 && static_cast<int64_t>(ep.labels.size()) != steps) {
      problems.push_back({kLabels, std::to_string(steps) + " labels (as /observations/qpos)",
                          std::to_string(ep.labels.size()) + " labels"});
    }
    for (size_t i = 0; i < ep.labels.size(); ++i) {
      if (ep.labels[i] >= kNumAffordances) {
        problems.push_back({kLabels, "labels 0 (no-contact), 1 (success) or 2 (failure)",
                            std::to_string(ep.labels[i]) + " at [" + std::to_string(i) + "]"});
        break;
      }
    }
  }
  if (intact(broken, kTimes) && !ep.t.empty()) {
    if (steps >= 0 && static_cast<int64_t>(ep.t.size()) != steps) {
      problems.push_back({kTimes, std::to_string(steps) + " times (as /observations/qpos)",
                          std::to_string(ep.t.size()) + " times"});
    }
    check_finite(ep.t, {static_cast<int64_t>(ep.t.size())}, kTimes, problems);
    check_increasing(ep.t, kTimes, problems);
    check_rate_matches(ep.t, ep.control_rate_hz, kTimes, "control_rate_hz", problems);
  }
}

/// Tactile samples with their own timestamps: as many as samples, alongside the control-step
/// times, finite, increasing and at tactile_rate_hz.
void check_tactile_times(const Episode& ep, const std::set<std::string>& broken,
                         std::vector<EpisodeProblem>& problems) {
  const int64_t samples = ep.tactile.dim(0);
  if (static_cast<int64_t>(ep.tactile_t.size()) != samples) {
    problems.push_back({kTactileTimes,
                        std::to_string(samples) + " times (as /observations/tactile)",
                        std::to_string(ep.tactile_t.size()) + " times"});
  }
  if (ep.t.empty() && intact(broken, kTimes)) {
    problems.push_back({kTimes, "control-step times alongside /observations/tactile_t", "missing"});
  }
  check_finite(ep.tactile_t, {static_cast<int64_t>(ep.tactile_t.size())}, kTactileTimes, problems);
  check_increasing(ep.tactile_t, kTactileTimes, problems);
  check_rate_matches(ep.tactile_t, ep.tactile_rate_hz, kTactileTimes, "tactile_rate_hz", problems);
}

/// Tactile samples without timestamps: tactile_rate_hz must be a whole multiple of
/// control_rate_hz, and the sample count that multiple of the step count.
void check_tactile_rate_ratio(const Episode& ep, int64_t steps,
                              std::vector<EpisodeProblem>& problems) {
  const int64_t samples = ep.tactile.dim(0);
  const double ratio = ep.tactile_rate_hz / ep.control_rate_hz;
  const double whole = std::round(ratio);
  // An infinite or absurd ratio (a rate near 0 or past 1e9 samples a step) has no count to cast.
  if (!std::isfinite(ratio) || whole < 1 || whole > 1e9 || std::abs(ratio - whole) > 1e-6 * ratio) {
    problems.push_back(
        {"attribute tactile_rate_hz",
         "an integer multiple of control_rate_hz = " + number_text(ep.control_rate_hz) +
             " Hz (or timestamps /observations/t and /observations/tactile_t)",
         number_text(ep.tactile_rate_hz) + " Hz (ratio " + number_text(ratio) + ")"});
  } else if (samples != steps * static_cast<int64_t>(whole)) {
    problems.push_back({kTactile,
                        std::to_string(steps * static_cast<int64_t>(whole)) + " samples (" +
                            std::to_string(steps) + " steps x " + number_text(whole) +
                            " samples per step)",
                        std::to_string(samples) + " samples"});
  }
}

/// Without tactile samples, nothing may describe them: a rate, a layout or sample times
/// would say the file holds a stream it does not.
void check_undeclared_tactile(const Episode& ep, const std::set<std::string>& broken,
                              std::vector<EpisodeProblem>& problems) {
  const char* expected = "only together with /observations/tactile";
  if (intact(broken, kTactileTimes) && !ep.tactile_t.empty()) {
    problems.push_back({kTactileTimes, expected, "tactile times without tactile data"});
  }
  if (intact(broken, "attribute tactile_rate_hz") && ep.tactile_rate_hz != 0.0) {
    problems.push_back({"attribute tactile_rate_hz", expected,
                        number_text(ep.tactile_rate_hz) + " Hz without tactile data"});
  }
  if (intact(broken, kLayout) && !ep.tactile_layout_mm.empty()) {
    problems.push_back(
        {kLayout, expected,
         "a layout " + shape_string(ep.tactile_layout_mm.shape) + " without tactile data"});
  }
  if (intact(broken, kTactileNames) && !ep.tactile_names.empty()) {
    problems.push_back({kTactileNames, expected,
                        std::to_string(ep.tactile_names.size()) + " names without tactile data"});
  }
}

/// The taxel layout against the tactile data's [N, S, M(, 3)] shape.
void check_layout(const Episode& ep, std::vector<EpisodeProblem>& problems) {
  const int64_t sensors = ep.tactile.dim(1), taxels = ep.tactile.dim(2);
  const std::string m = std::to_string(taxels), sm = std::to_string(sensors) + ", " + m;
  const std::string shapes = "float32 [" + m + ", 2] or [" + sm + ", 2] taxel positions (x, y, mm)";
  const NdArray<float>& layout = ep.tactile_layout_mm;
  if (layout.empty()) {
    if (taxels != 1 && taxels != kMagnetometersPerSensor) {
      problems.push_back({kLayout,
                          shapes + ": required for " + m +
                              " taxels per sensor (only 1 or 5 have a default layout)",
                          "none"});
    }
  } else if (layout.shape != std::vector<int64_t>{taxels, 2} &&
             layout.shape != std::vector<int64_t>{sensors, taxels, 2}) {
    problems.push_back({kLayout, shapes + " for the tactile data " + shape_string(ep.tactile.shape),
                        shape_string(layout.shape)});
  } else {
    check_finite(layout.data, layout.shape, kLayout, problems);
  }
}

/// Optional names (empty: none given): `count` of them, distinct and non-empty. `noun` says
/// what they name ("sensor"), `per` what each belongs to ("one per sensor of ...").
void check_names(const std::vector<std::string>& names, int64_t count, const char* object,
                 const std::string& noun, const std::string& per,
                 std::vector<EpisodeProblem>& problems) {
  if (names.empty()) return;
  const std::set<std::string> unique(names.begin(), names.end());
  if (static_cast<int64_t>(names.size()) != count) {
    problems.push_back({object, std::to_string(count) + " " + noun + " names (" + per + ")",
                        std::to_string(names.size()) + " names"});
  } else if (unique.size() != names.size() || unique.count("")) {
    problems.push_back(
        {object, "distinct, non-empty " + noun + " names", "\"" + join(names, "\", \"") + "\""});
  }
}

/// The joint and action names against qpos's and action's widths.
void check_robot_names(const Episode& ep, const std::set<std::string>& broken,
                       std::vector<EpisodeProblem>& problems) {
  if (intact(broken, kJointNames) && intact(broken, kQpos) && ep.qpos.rank() == 2) {
    check_names(ep.joint_names, ep.qpos.dim(1), kJointNames, "joint",
                "one per column of " + std::string(kQpos) + " " + shape_string(ep.qpos.shape),
                problems);
  }
  if (intact(broken, kActionNames) && intact(broken, kAction) && ep.action.rank() == 2) {
    check_names(ep.action_names, ep.action.dim(1), kActionNames, "action",
                "one per column of " + std::string(kAction) + " " + shape_string(ep.action.shape),
                problems);
  }
}

/// The tactile samples: shape, finite values, rate, and their timing against the steps.
void check_tactile(const Episode& ep, const std::set<std::string>& broken, int64_t steps,
                   std::vector<EpisodeProblem>& problems) {
  if (!ep.has_tactile()) {
    check_undeclared_tactile(ep, broken, problems);
    return;
  }
  if (!intact(broken, kTactile)) return;
  const auto& shape = ep.tactile.shape;
  const bool vectors = shape.size() == 4 && shape[3] == 3;
  if ((shape.size() != 3 && !vectors) || shape[0] < 1 || shape[1] < 1 || shape[2] < 1) {
    problems.push_back({kTactile,
                        "float32 [N, S, M] (N >= 1 samples of S sensors x M taxels) or "
                        "[N, S, M, 3] field vectors",
                        shape_string(shape)});
    return;
  }
  check_finite(ep.tactile.data, ep.tactile.shape, kTactile, problems);
  if (intact(broken, kLayout)) check_layout(ep, problems);
  if (intact(broken, kTactileNames)) {
    check_names(ep.tactile_names, ep.tactile.dim(1), kTactileNames, "sensor",
                "one per sensor of " + std::string(kTactile) + " " + shape_string(ep.tactile.shape),
                problems);
  }
  if (!intact(broken, "attribute tactile_rate_hz")) return;
  if (!valid_rate_hz(ep.tactile_rate_hz)) {
    problems.push_back(
        {"attribute tactile_rate_hz", "a positive rate in Hz (required with /observations/tactile)",
         ep.tactile_rate_hz == 0.0 ? std::string("missing") : number_text(ep.tactile_rate_hz)});
    return;
  }
  if (!ep.tactile_t.empty()) {
    if (intact(broken, kTactileTimes)) check_tactile_times(ep, broken, problems);
    return;
  }
  if (!valid_rate_hz(ep.control_rate_hz) || steps < 0) return;
  check_tactile_rate_ratio(ep, steps, problems);
}

}  // namespace

std::vector<EpisodeProblem> validate_episode(const Episode& ep,
                                             const std::set<std::string>& broken) {
  std::vector<EpisodeProblem> problems;
  check_attributes(ep, problems);
  // The step count comes from qpos's shape even when its dtype is wrong, so that the other
  // lengths are still checked against it.
  const bool qpos_shape_ok = ep.qpos.rank() == 2 && ep.qpos.dim(0) >= 1 && ep.qpos.dim(1) >= 1;
  const int64_t steps = qpos_shape_ok ? ep.qpos.dim(0) : -1;
  check_step_arrays(ep, broken, qpos_shape_ok, steps, problems);
  check_robot_names(ep, broken, problems);
  check_labels_times(ep, broken, steps, problems);
  check_tactile(ep, broken, steps, problems);
  return problems;
}

const char* affordance_name(int label) {
  switch (label) {
    case 0:
      return "no-contact";
    case 1:
      return "success";
    case 2:
      return "failure";
    default:
      return "unknown";
  }
}

const std::vector<std::string>& affordance_names() {
  static const std::vector<std::string> names = {"no-contact", "success", "failure"};
  return names;
}

std::map<std::string, int64_t> counts_by_affordance(
    const std::array<int64_t, kNumAffordances>& counts) {
  std::map<std::string, int64_t> named;
  for (int k = 0; k < kNumAffordances; ++k) named[affordance_name(k)] = counts[k];
  return named;
}

const std::array<std::array<float, 2>, kMagnetometersPerSensor>& default_tactile_layout_mm() {
  // A plus: centre, then -x, +x, -y, +y, 5 mm apart (a 5-chip ReSkin/AnySkin-style pad).
  static const std::array<std::array<float, 2>, kMagnetometersPerSensor> layout = {
      {{0.f, 0.f}, {-5.f, 0.f}, {5.f, 0.f}, {0.f, -5.f}, {0.f, 5.f}}};
  return layout;
}

std::vector<int64_t> TactileGeometry::sample_shape() const {
  if (axes == 1) return {sensors, taxels};
  return {sensors, taxels, axes};
}

std::string TactileGeometry::text() const {
  std::string out = std::to_string(sensors) + (sensors == 1 ? " sensor" : " sensors");
  if (!names.empty()) out += " (" + join(names) + ")";
  out += " x " + std::to_string(taxels) + (taxels == 1 ? " taxel, " : " taxels, ");
  return out + std::to_string(axes) + (axes == 1 ? " axis" : " axes");
}

void TactileGeometry::validate(const std::string& source) const {
  const std::string where = source.empty() ? "tactile_geometry: " : source + ": tactile_geometry.";
  auto refuse = [&](const char* field, const std::string& expected, const std::string& found) {
    throw Error(where + field + ": expected " + expected + ", found " + found);
  };
  if (sensors < 1) refuse("sensors", "at least 1 sensor", std::to_string(sensors));
  if (taxels < 1) refuse("taxels", "at least 1 taxel per sensor", std::to_string(taxels));
  if (axes != 1 && axes != 3) refuse("axes", "1 or 3", std::to_string(axes));
  if (static_cast<int64_t>(names.size()) != sensors) {
    refuse("names", std::to_string(sensors) + " names", std::to_string(names.size()));
  }
  const std::set<std::string> unique(names.begin(), names.end());
  if (unique.size() != names.size() || unique.count("")) {
    refuse("names", "distinct, non-empty sensor names", "\"" + join(names, "\", \"") + "\"");
  }
  if (static_cast<int64_t>(layout_mm.size()) != sensors * taxels * 2) {
    refuse("layout_mm",
           std::to_string(sensors * taxels * 2) + " numbers ([" + std::to_string(sensors) + ", " +
               std::to_string(taxels) + ", 2])",
           std::to_string(layout_mm.size()) + " numbers");
  }
}

bool TactileGeometry::same_counts(const TactileGeometry& o) const {
  return sensors == o.sensors && taxels == o.taxels && axes == o.axes;
}

bool TactileGeometry::operator==(const TactileGeometry& o) const {
  return same_counts(o) && names == o.names && layout_mm == o.layout_mm;
}

namespace {

std::vector<std::string> default_sensor_names(int64_t sensors) {
  std::vector<std::string> names;
  for (int64_t s = 0; s < sensors; ++s) names.push_back("sensor_" + std::to_string(s));
  return names;
}

/// [S, M, 2]: `layout` ([M, 2] shared, or [S, M, 2]), else the default for M taxels.
std::vector<float> per_sensor_layout(const NdArray<float>& layout, int64_t sensors,
                                     int64_t taxels) {
  const auto per_sensor = static_cast<size_t>(2 * taxels);
  if (layout.rank() == 3) return layout.data;
  std::vector<float> one(per_sensor, 0.0f);
  if (!layout.empty()) {
    one = layout.data;
  } else if (taxels == kMagnetometersPerSensor) {
    for (size_t m = 0; m < static_cast<size_t>(taxels); ++m) {
      one[2 * m] = default_tactile_layout_mm()[m][0];
      one[2 * m + 1] = default_tactile_layout_mm()[m][1];
    }
  }
  std::vector<float> all;
  for (int64_t s = 0; s < sensors; ++s) all.insert(all.end(), one.begin(), one.end());
  return all;
}

}  // namespace

TactileGeometry paper_tactile_geometry() {
  TactileGeometry g;
  g.names = default_sensor_names(kTactileSensors);
  g.layout_mm = per_sensor_layout({}, kTactileSensors, kMagnetometersPerSensor);
  return g;
}

TactileGeometry make_tactile_geometry(const std::vector<int64_t>& sample_shape,
                                      const NdArray<float>& layout_mm,
                                      const std::vector<std::string>& names,
                                      const std::string& source) {
  const auto refuse = [&](const char* what, const std::string& expected, const std::string& found) {
    throw Error(source + ": " + what + ": expected " + expected + ", found " + found);
  };
  const bool counts =
      (sample_shape.size() == 2 || sample_shape.size() == 3) &&
      std::all_of(sample_shape.begin(), sample_shape.end(), [](int64_t d) { return d >= 1; });
  if (!counts || (sample_shape.size() == 3 && sample_shape[2] != 3)) {
    refuse("sample_shape", "[S, M] values or [S, M, 3] field vectors", shape_string(sample_shape));
  }
  TactileGeometry g;
  g.sensors = sample_shape[0];
  g.taxels = sample_shape[1];
  g.axes = sample_shape.size() == 3 ? 3 : 1;
  const std::string m = std::to_string(g.taxels);
  const std::string layouts =
      "[" + m + ", 2] or [" + std::to_string(g.sensors) + ", " + m + ", 2] taxel positions (mm)";
  if (layout_mm.empty() && g.taxels != 1 && g.taxels != kMagnetometersPerSensor) {
    refuse("layout_mm", layouts + ": required for " + m + " taxels per sensor", "none");
  }
  if (!layout_mm.empty() && layout_mm.shape != std::vector<int64_t>{g.taxels, 2} &&
      layout_mm.shape != std::vector<int64_t>{g.sensors, g.taxels, 2}) {
    refuse("layout_mm", layouts, shape_string(layout_mm.shape));
  }
  g.names = names.empty() ? default_sensor_names(g.sensors) : names;
  g.layout_mm = per_sensor_layout(layout_mm, g.sensors, g.taxels);
  g.validate(source);
  return g;
}

TactileGeometry tactile_geometry(const Episode& ep, const std::string& source) {
  CRAFT_DEMAND(ep.tactile.rank() >= 3, "tactile_geometry: an episode with tactile data");
  const std::vector<int64_t> sample(ep.tactile.shape.begin() + 1, ep.tactile.shape.end());
  return make_tactile_geometry(sample, ep.tactile_layout_mm, ep.tactile_names, source);
}

RobotDescription episode_robot(const Episode& ep) {
  RobotDescription robot;
  const int64_t joints = ep.qpos.rank() == 2 ? ep.qpos.dim(1) : 0;
  const int64_t actions = ep.action.rank() == 2 ? ep.action.dim(1) : 0;
  // The simulator's recordings from before it named its joints are the paper's robot.
  const bool paper = ep.sim && ep.task == "unscrew" &&
                     joints == static_cast<int64_t>(paper_robot_joint_names().size());
  robot.joint_names = !ep.joint_names.empty() ? ep.joint_names
                      : paper                 ? paper_robot_joint_names()
                                              : default_names(joints, "joint");
  robot.action_names = resolved_action_names(ep.action_names, actions, robot.joint_names);
  for (const auto& [camera, frames] : ep.images) {
    robot.cameras.push_back(
        {camera, frames.rank() == 4 ? frames.dim(1) : 0, frames.rank() == 4 ? frames.dim(2) : 0});
  }
  return robot;
}

std::vector<CommandRange> episode_command_ranges(const Episode& ep) {
  const RobotDescription robot = episode_robot(ep);
  const int64_t steps = ep.num_steps();
  std::vector<CommandRange> ranges;
  for (int64_t a = 0; a < robot.action_dim(); ++a) {
    const std::string& name = robot.action_names[static_cast<size_t>(a)];
    const auto joint = std::find(robot.joint_names.begin(), robot.joint_names.end(), name);
    const int64_t j = joint == robot.joint_names.end() ? -1 : joint - robot.joint_names.begin();
    CommandRange r{name, ep.action.row(0)[a], ep.action.row(0)[a], 0.0};
    const auto see = [&r](double v) {
      r.lower = std::min(r.lower, v);
      r.upper = std::max(r.upper, v);
    };
    for (int64_t t = 0; t < steps; ++t) {
      see(ep.action.row(t)[a]);
      if (j >= 0) see(ep.qpos.row(t)[j]);
      const double from = t > 0 ? ep.action.row(t - 1)[a] : j >= 0 ? ep.qpos.row(0)[j] : NAN;
      if (std::isfinite(from)) {
        r.max_step = std::max(r.max_step, std::abs(ep.action.row(t)[a] - from));
      }
    }
    ranges.push_back(r);
  }
  return ranges;
}

NdArray<float> tactile_magnitudes(const Episode& ep) {
  if (ep.tactile.rank() != 4) return ep.tactile;
  NdArray<float> out({ep.tactile.dim(0), ep.tactile.dim(1), ep.tactile.dim(2)});
  for (size_t i = 0; i < out.data.size(); ++i) {
    const float x = ep.tactile.data[3 * i], y = ep.tactile.data[3 * i + 1],
                z = ep.tactile.data[3 * i + 2];
    out.data[i] = std::sqrt(x * x + y * y + z * z);
  }
  return out;
}

std::string format_problem(const std::string& file, const EpisodeProblem& p) {
  return file + ": " + p.object + ": expected " + p.expected + ", found " + p.found;
}

namespace {

std::string episode_error_message(const std::string& file,
                                  const std::vector<EpisodeProblem>& problems) {
  std::string message = file + ": " + std::to_string(problems.size()) + " problem" +
                        (problems.size() == 1 ? "" : "s") + " in the episode file";
  for (const auto& p : problems) message += "\n  " + format_problem(file, p);
  return message;
}

}  // namespace

EpisodeError::EpisodeError(std::string file, std::vector<EpisodeProblem> problems)
    : Error(episode_error_message(file, problems)),
      file_(std::move(file)),
      problems_(std::move(problems)) {}

std::vector<int64_t> tactile_step_ends(const Episode& ep) {
  const int64_t steps = ep.num_steps();
  std::vector<int64_t> ends(static_cast<size_t>(steps), 0);
  if (!ep.has_tactile()) return ends;
  if (!ep.tactile_t.empty() && !ep.t.empty()) {
    for (int64_t k = 0; k < steps; ++k) {
      ends[k] = std::upper_bound(ep.tactile_t.begin(), ep.tactile_t.end(), ep.t[k]) -
                ep.tactile_t.begin();
    }
    return ends;
  }
  const auto per_step = static_cast<int64_t>(std::llround(ep.tactile_rate_hz / ep.control_rate_hz));
  for (int64_t k = 0; k < steps; ++k) ends[k] = (k + 1) * per_step;
  return ends;
}

}  // namespace craft
