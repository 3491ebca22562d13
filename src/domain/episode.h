#pragma once
// The domain terms every layer speaks: the task affordance z, the tactile skin's geometry, and
// the Episode, one demonstration or rollout in memory with its checks. The file format that
// stores it is datasets/episode.h (docs/episode-format.md); its object names are here, because
// a problem names the object it is about.

#include <array>
#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/ndarray.h"
#include "domain/robot.h"

namespace craft {

/// The episode file's objects, as problems name them.
namespace episode_paths {
inline constexpr const char* kQpos = "/observations/qpos";
inline constexpr const char* kQvel = "/observations/qvel";
inline constexpr const char* kImages = "/observations/images";
inline constexpr const char* kTactile = "/observations/tactile";
inline constexpr const char* kLayout = "/observations/tactile_layout_mm";
inline constexpr const char* kTactileNames = "/observations/tactile_names";
inline constexpr const char* kTimes = "/observations/t";
inline constexpr const char* kTactileTimes = "/observations/tactile_t";
inline constexpr const char* kJointNames = "/observations/joint_names";
inline constexpr const char* kAction = "/action";
inline constexpr const char* kActionNames = "/action_names";
inline constexpr const char* kLabels = "/labels/affordance";
}  // namespace episode_paths

/// The task affordance z.
enum class Affordance : uint8_t { kNoContact = 0, kSuccess = 1, kFailure = 2 };
inline constexpr int kNumAffordances = 3;
/// "no-contact", "success", "failure".
const char* affordance_name(int label);
const std::vector<std::string>& affordance_names();
/// Counts per affordance keyed by name ({"no-contact": n0, "success": n1, "failure": n2}).
std::map<std::string, int64_t> counts_by_affordance(
    const std::array<int64_t, kNumAffordances>& counts);

inline constexpr int kTactileSensors = 2;          ///< the paper's: left and right finger pad
inline constexpr int kMagnetometersPerSensor = 5;  ///< the paper's, per pad
/// The newest episode format. Version 2 added tactile geometries other than the paper's
/// (tactile_names, per-sensor layouts), version 3 the robot's joint and action names; a file is
/// written as the oldest version that holds it (version 1 for the paper's skin, unnamed joints).
inline constexpr int kCraftFormatVersion = 3;
inline constexpr int kCraftFormatSkins = 2;
inline constexpr int kCraftFormatPaperGeometry = 1;
inline constexpr double kDefaultControlRateHz = 50.0;  ///< ACT's DT = 0.02 s

/// Default magnetometer positions on a pad, in mm, [5, 2] as (x, y): a centre and four
/// around it, as on a 5-chip ReSkin/AnySkin-style board. Used when the file has no layout.
const std::array<std::array<float, 2>, kMagnetometersPerSensor>& default_tactile_layout_mm();

struct Episode;

/// A tactile skin: S sensors (pads) x M taxels, each read as 1 value (a field magnitude, or a
/// single-channel sensor such as a vibration pickup) or as 3 (the field vector: x and y in the
/// pad's plane, z normal to it).
struct TactileGeometry {
  int64_t sensors = kTactileSensors;
  int64_t taxels = kMagnetometersPerSensor;
  int64_t axes = 1;                ///< 1 or 3
  std::vector<std::string> names;  ///< [S]
  std::vector<float> layout_mm;    ///< [S, M, 2]: (x, y) of each taxel on its pad, mm

  /// How run folders and bundle manifests record it (core/config.h).
  template <class V>
  void fields(V& v) {
    v("sensors", sensors);
    v("taxels", taxels);
    v("axes", axes);
    v("names", names);
    v("layout_mm", layout_mm);
  }
  /// Error "<source>: <field>: expected ..., found ..." for counts below 1, axes other than 1
  /// or 3, or names and layout of other lengths than the counts give.
  void validate(const std::string& source = "") const;
  /// [S, M] or [S, M, 3]: one sample's shape.
  std::vector<int64_t> sample_shape() const;
  int64_t values_per_sample() const { return sensors * taxels * axes; }
  /// "2 sensors (sensor_0, sensor_1) x 5 taxels, 1 axis".
  std::string text() const;
  /// Only the S, M, A counts, as a shape check needs.
  bool same_counts(const TactileGeometry& other) const;
  bool operator==(const TactileGeometry& other) const;
  bool operator!=(const TactileGeometry& other) const { return !(*this == other); }
};

/// The paper's skin: 2 pads (sensor_0 = left, sensor_1 = right) x 5 magnetometers, magnitudes,
/// the default layout.
TactileGeometry paper_tactile_geometry();

/// The geometry of samples shaped `sample_shape` ([S, M] or [S, M, 3]) by an episode file's
/// rules: `layout_mm` [M, 2] serves every sensor, [S, M, 2] gives each its own, empty gives
/// the default layout for 5 taxels and (0, 0) for 1 (other counts need one); empty `names`
/// gives "sensor_0", "sensor_1", ... Error "<source>: <what>: expected ..., found ..." when a
/// shape or a count does not fit.
TactileGeometry make_tactile_geometry(const std::vector<int64_t>& sample_shape,
                                      const NdArray<float>& layout_mm,
                                      const std::vector<std::string>& names,
                                      const std::string& source);

/// The geometry of an episode's tactile data (a valid episode with tactile): the counts from
/// /observations/tactile's shape, the layout from tactile_layout_mm ([M, 2] serves every
/// sensor; absent, the default layout for 5 taxels and (0, 0) for 1), the names from
/// tactile_names (absent: "sensor_0", "sensor_1", ...).
/// `source` names the episode in errors (for one that fails validation).
TactileGeometry tactile_geometry(const Episode& episode, const std::string& source = "episode");

/// The robot a valid episode records: its joint names (joint_0, ... where it names none), its
/// action names (resolved_action_names) and its cameras with their frame sizes.
RobotDescription episode_robot(const Episode& episode);

/// What each command entry of a valid episode did (CommandRange), in episode_robot's order.
std::vector<CommandRange> episode_command_ranges(const Episode& episode);

/// The per-taxel field magnitudes [N, S, M] of an episode's tactile data: the data itself
/// when it has one axis, |(x, y, z)| when it has three.
NdArray<float> tactile_magnitudes(const Episode& episode);

struct Episode {
  // Root attributes.
  bool sim = false;
  int craft_format = kCraftFormatVersion;  ///< 0: a plain ACT/ALOHA file
  double control_rate_hz = kDefaultControlRateHz;
  double tactile_rate_hz = 0.0;  ///< 0 when there is no tactile data
  std::string torque_condition;  ///< "", "sufficient" or "insufficient"
  std::string task;

  NdArray<float> qpos;                             ///< [T, D] joint angles, rad
  NdArray<float> qvel;                             ///< [T, D] rad/s
  NdArray<float> action;                           ///< [T, A] joint targets
  std::vector<std::string> joint_names;            ///< [D] (empty: joint_0, joint_1, ...)
  std::vector<std::string> action_names;           ///< [A] (empty: resolved_action_names)
  std::map<std::string, NdArray<uint8_t>> images;  ///< camera -> [T, H, W, 3] RGB
  /// [N, S, M] values (field magnitudes, µT) or [N, S, M, 3] field vectors (empty: none).
  NdArray<float> tactile;
  NdArray<float> tactile_layout_mm;        ///< [M, 2] or [S, M, 2] (empty: default layout)
  std::vector<std::string> tactile_names;  ///< [S] (empty: sensor_0, sensor_1, ...)
  std::vector<double> t;                   ///< [T] control-step times, s (empty: none)
  std::vector<double> tactile_t;  ///< [N] tactile sample times, s, same clock (empty: none)
  std::vector<uint8_t> labels;    ///< [T] affordance per step (empty: none)
  /// How the labels were made ("" = not said: the simulator's, or the user's own), e.g. by
  /// craft label from the episode's outcome (datasets/labels.h).
  std::string labels_source;
  /// How the episode ended, as its recording says: "", "success" or "failure".
  std::string outcome;

  int64_t num_steps() const { return qpos.empty() ? 0 : qpos.dim(0); }
  int64_t num_tactile_samples() const { return tactile.empty() ? 0 : tactile.dim(0); }
  bool has_tactile() const { return !tactile.empty(); }
  double duration_s() const { return static_cast<double>(num_steps()) / control_rate_hz; }
};

/// One thing wrong with a file: `object` is the dataset or attribute path ("/action",
/// "attribute tactile_rate_hz").
struct EpisodeProblem {
  std::string object;
  std::string expected;
  std::string found;
};

/// "<file>: <object>: expected <expected>, found <found>".
std::string format_problem(const std::string& file, const EpisodeProblem& problem);

/// Checks an in-memory episode: shapes, lengths, label range, finite values, rates,
/// timestamps and tactile alignment. Empty when valid. `broken` names objects a reader
/// already found malformed, whose checks are skipped.
std::vector<EpisodeProblem> validate_episode(const Episode& episode,
                                             const std::set<std::string>& broken = {});

/// A rate in Hz that can be used: finite and > 0.
bool valid_rate_hz(double hz);

/// Per control step t, the exclusive end index of the tactile samples it owns: step t owns
/// [ends[t-1], ends[t]). With timestamps, samples with time <= t's time; otherwise
/// R = tactile_rate_hz / control_rate_hz samples per step. Requires a valid episode.
std::vector<int64_t> tactile_step_ends(const Episode& episode);

/// Thrown by read/write with every problem of the file, one per line (exit code 1).
class EpisodeError : public Error {
 public:
  EpisodeError(std::string file, std::vector<EpisodeProblem> problems);
  const std::string& file() const { return file_; }
  const std::vector<EpisodeProblem>& problems() const { return problems_; }

 private:
  std::string file_;
  std::vector<EpisodeProblem> problems_;
};

}  // namespace craft
