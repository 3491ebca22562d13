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

namespace craft {

/// The episode file's objects, as problems name them.
namespace episode_paths {
inline constexpr const char* kQpos = "/observations/qpos";
inline constexpr const char* kQvel = "/observations/qvel";
inline constexpr const char* kImages = "/observations/images";
inline constexpr const char* kTactile = "/observations/tactile";
inline constexpr const char* kLayout = "/observations/tactile_layout_mm";
inline constexpr const char* kTimes = "/observations/t";
inline constexpr const char* kTactileTimes = "/observations/tactile_t";
inline constexpr const char* kAction = "/action";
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

inline constexpr int kTactileSensors = 2;          ///< left and right finger of the left gripper
inline constexpr int kMagnetometersPerSensor = 5;  ///< per sensor pad
inline constexpr int kCraftFormatVersion = 1;
inline constexpr double kDefaultControlRateHz = 50.0;  ///< ACT's DT = 0.02 s

/// Default magnetometer positions on a pad, in mm, [5, 2] as (x, y): a centre and four
/// around it, as on a 5-chip ReSkin/AnySkin-style board. Used when the file has no layout.
const std::array<std::array<float, 2>, kMagnetometersPerSensor>& default_tactile_layout_mm();

struct Episode {
  // Root attributes.
  bool sim = false;
  int craft_format = kCraftFormatVersion;  ///< 0: a plain ACT/ALOHA file
  double control_rate_hz = kDefaultControlRateHz;
  double tactile_rate_hz = 0.0;  ///< 0 when there is no tactile data
  std::string torque_condition;  ///< "", "sufficient" or "insufficient"
  std::string task;

  NdArray<float> qpos;                             ///< [T, D] joint angles, rad, ALOHA order
  NdArray<float> qvel;                             ///< [T, D] rad/s
  NdArray<float> action;                           ///< [T, A] joint targets
  std::map<std::string, NdArray<uint8_t>> images;  ///< camera -> [T, H, W, 3] RGB
  NdArray<float> tactile;                          ///< [N, 2, 5] field magnitude, µT (empty: none)
  NdArray<float> tactile_layout_mm;                ///< [5, 2] (empty: default layout)
  std::vector<double> t;                           ///< [T] control-step times, s (empty: none)
  std::vector<double> tactile_t;  ///< [N] tactile sample times, s, same clock (empty: none)
  std::vector<uint8_t> labels;    ///< [T] affordance per step (empty: none)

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
