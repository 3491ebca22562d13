#pragma once
// CRAFT recorder: writes one episode file (docs/episode-format.md) while the robot runs.
//
// Open it for a robot and a skin, append each stream on its own clock as it arrives (tactile
// samples, one control step's joints and commands, camera frames), from any thread and in any
// order between streams, then close it with the outcome. The file on disk grows as it records:
// a writer thread that the recorder owns appends to chunked HDF5 datasets and flushes them at
// least every RecorderOptions::flush_interval_s, so nothing sits in memory for longer and a
// killed recording loses no more than that. Such a file reads as unfinished (`craft inspect`);
// `craft inspect --recover FILE` keeps it up to its last complete control step.
//
// Guarantees:
// - No exception crosses this API; every call returns a Status with a message.
// - Within one stream, times must increase: a sample at or before the stream's last one is
//   refused (kInvalidArgument) and counted; a gap longer than RecorderOptions::clock_jump_s is
//   kept and reported. A stream that stopped before the end is reported at close.
// - A camera's frames are stored one per control step, as the format has them: each step gets
//   the newest frame taken at or before its time (RecordingReport counts the frames repeated
//   and the frames skipped).
// - The file is valid CRAFT format the moment close() returns kOk.
//
// The public header of libcraft_recorder; it needs the standard library only.

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace craft::recorder {

enum class StatusCode : int {
  kOk = 0,
  kInvalidArgument,  ///< a call's arguments are malformed, or a time goes back
  kIoError,          ///< the file cannot be created or written
  kClosed,           ///< the recorder is closed (or failed earlier: the message says why)
};

struct Status {
  StatusCode code = StatusCode::kOk;
  std::string message;
  bool ok() const { return code == StatusCode::kOk; }
};

/// A camera of the robot: its frames are RGB [height, width, 3] uint8, row-major.
struct Camera {
  std::string name;
  int64_t height = 0;  ///< px
  int64_t width = 0;
};

/// What one control step records: the joint angles and velocities [D] and the commands sent [A].
struct Robot {
  std::vector<std::string> joint_names;   ///< [D]
  std::vector<std::string> action_names;  ///< [A]; empty: the joints' (A = D)
  std::vector<Camera> cameras;
};

/// The tactile skin: S sensors x M taxels, each 1 value or a 3-axis field vector. sensors = 0:
/// no skin.
struct Skin {
  int64_t sensors = 0;
  int64_t taxels = 0;
  int64_t axes = 1;                ///< 1 or 3
  std::vector<std::string> names;  ///< [S] (empty: sensor_0, sensor_1, ...)
  std::vector<float> layout_mm;    ///< [M, 2] or [S, M, 2] taxel positions (empty: default)
  double rate_hz = 0.0;            ///< the driver's nominal rate
};

struct RecorderOptions {
  double control_rate_hz = 50.0;
  std::string task;
  /// The recorder writes what it has and flushes the file at least this often: the most that a
  /// killed recording loses.
  double flush_interval_s = 0.5;
  int image_gzip_level = 1;  ///< 0 = raw frames; 1-9 deflate (one frame per chunk)
  /// A gap between two samples of one stream longer than this is reported (kept, not refused).
  double clock_jump_s = 0.5;
  /// Data appended but not yet written, in bytes: an append waits for the writer beyond it.
  int64_t queue_limit_bytes = int64_t{256} << 20;
  // Of generated episodes (craft generate).
  bool sim = false;
  std::string torque_condition;  ///< "", "sufficient" or "insufficient"
};

enum class Outcome : uint8_t { kUnknown = 0, kSuccess = 1, kFailure = 2 };

struct Closing {
  Outcome outcome = Outcome::kUnknown;  ///< stored as the root attribute "outcome"
  /// The affordance per control step [T] (0 no-contact, 1 success, 2 failure); empty: none.
  std::vector<uint8_t> labels;
  std::string labels_source;  ///< how the labels were made (empty: not said)
  /// Free-form key / value attributes, stored on the group /metadata.
  std::vector<std::pair<std::string, std::string>> attributes;
};

/// One stream's account at close.
struct StreamReport {
  std::string name;     ///< "tactile", "control", "camera <name>"
  int64_t samples = 0;  ///< written (tactile samples, steps, frames received)
  double first_s = 0.0;
  double last_s = 0.0;
  double largest_gap_s = 0.0;
  int64_t refused = 0;  ///< samples whose time went back
  int64_t jumps = 0;    ///< gaps longer than clock_jump_s
  /// Seconds between this stream's last sample and the last control step (> clock_jump_s: it
  /// stopped arriving).
  double stopped_before_end_s = 0.0;
};

struct RecordingReport {
  int64_t steps = 0;
  double duration_s = 0.0;
  std::vector<StreamReport> streams;
  int64_t frames_repeated = 0;  ///< steps that reused an earlier frame (a camera slower than steps)
  int64_t frames_skipped = 0;   ///< frames that no step took (a camera faster than steps)
  int64_t peak_queued_bytes = 0;
  int64_t waits = 0;  ///< appends that waited for the writer (queue_limit_bytes)
  /// One line per problem the file still records: a stream that stopped, clock jumps, refusals.
  std::vector<std::string> warnings;
};

class Recorder {
 public:
  /// Creates `path` (replacing a file there) and starts the writer.
  static Status open(const std::string& path, const Robot& robot, const Skin& skin,
                     const RecorderOptions& options, std::unique_ptr<Recorder>* out);
  /// Closes with an unknown outcome when close() was not called.
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  /// `samples` tactile samples, oldest first: `times_s` [n] and `values` [n, S, M] or [n, S, M, 3].
  Status append_tactile(const double* times_s, const float* values, int64_t samples);
  /// One control step: `qpos` [D] rad, `qvel` [D] rad/s (the format stores velocities: a driver
  /// without them gives finite differences), `action` [A] the commands sent.
  Status append_step(double time_s, const float* qpos, const float* qvel, const float* action);
  /// One frame of camera `camera` (its index in Robot::cameras), `rgb` [H, W, 3].
  Status append_frame(int64_t camera, double time_s, const uint8_t* rgb);
  /// Writes what is queued, the labels, outcome and attributes, and closes the file.
  Status close(const Closing& closing, RecordingReport* report = nullptr);

  const std::string& path() const;

 private:
  struct Impl;
  explicit Recorder(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

const char* outcome_name(Outcome outcome);  ///< "unknown", "success", "failure"

}  // namespace craft::recorder
