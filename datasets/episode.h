#pragma once
// The CRAFT episode format: one HDF5 file per episode, a superset of ACT/ALOHA's layout.
// docs/episode-format.md is the full description; this header is its C++ face.
//
// A plain ACT/ALOHA file (no craft_format attribute, no tactile, no labels) reads as an
// Episode with craft_format == 0, for the vision and proprioception uses.

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/ndarray.h"

namespace craft {

/// The task affordance z.
enum class Affordance : uint8_t { kNoContact = 0, kSuccess = 1, kFailure = 2 };
inline constexpr int kNumAffordances = 3;
/// "no-contact", "success", "failure".
const char* affordance_name(int label);
const std::vector<std::string>& affordance_names();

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
/// timestamps and tactile alignment. Empty when valid.
std::vector<EpisodeProblem> validate_episode(const Episode& episode);

/// Per control step t, the exclusive end index of the tactile samples it owns: step t owns
/// [ends[t-1], ends[t]). With timestamps, samples with time <= t's time; otherwise
/// R = tactile_rate_hz / control_rate_hz samples per step. Requires a valid episode.
std::vector<int64_t> tactile_step_ends(const Episode& episode);

struct EpisodeWriteOptions {
  int image_gzip_level = 1;  ///< 0 = no compression; images are chunked one frame per chunk
};

/// Validates, then writes atomically (temp file, then rename). Error lists every problem.
void write_episode(const std::string& path, const Episode& episode,
                   const EpisodeWriteOptions& options = {});

struct EpisodeReadOptions {
  bool images = true;                ///< false: leave Episode::images empty (fast)
  std::vector<std::string> cameras;  ///< which cameras to read; empty = all
};

/// Reads and validates; Error lists every problem found in the file.
Episode read_episode(const std::string& path, const EpisodeReadOptions& options = {});

struct CameraInfo {
  std::string name;
  int64_t height = 0;
  int64_t width = 0;
};

/// What `craft inspect` shows of one file. Never throws for bad content: problems are listed.
struct EpisodeSummary {
  std::string path;
  std::vector<EpisodeProblem> problems;
  bool sim = false;
  int craft_format = 0;
  double control_rate_hz = kDefaultControlRateHz;
  double tactile_rate_hz = 0.0;
  std::string torque_condition;
  std::string task;
  int64_t num_steps = 0;
  int64_t qpos_dim = 0;
  int64_t action_dim = 0;
  std::vector<CameraInfo> cameras;
  std::vector<int64_t> tactile_shape;  ///< as stored: [N, 2, 5] or [N, 2, 5, 3]
  int64_t num_tactile_samples = 0;
  bool has_timestamps = false;
  bool has_labels = false;
  std::array<int64_t, kNumAffordances> label_counts{};
  double duration_s() const { return static_cast<double>(num_steps) / control_rate_hz; }
  bool valid() const { return problems.empty(); }
};

EpisodeSummary inspect_episode(const std::string& path);

/// The episode files of a dataset folder (*.hdf5 and *.h5), sorted by name; a single file
/// path gives itself. Error when the path does not exist or the folder has none.
std::vector<std::string> list_episode_files(const std::string& path);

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
