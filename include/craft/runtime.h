#pragma once
// CRAFT robot runtime: the one header a robot's control process includes.
//
// Load an exported bundle (`craft export`), call reset() at the start of an episode, then
// step() once per control period with what the robot sensed since the last step. step()
// returns the joint targets to command and the perception state: the affordance estimator's
// probabilities, the filtered affordance z and the hierarchical mode (policy, recovery,
// awaiting the torque reset).
//
// Guarantees:
// - No exception crosses this API; every call returns a Status with a message.
// - Bad input never crashes: a non-finite observation, missing tactile samples or a
//   non-finite network output make step() hold the last command (or keep replaying the
//   recovery) and report it in StepResult::flags.
// - A faulty sensor (frozen, saturated, missing, a bad clock) is reported per channel and never
//   starts a recovery; the bundle's sensor_health.on_fault says what the command does.
// - The thread count is fixed at load (RuntimeOptions::threads). After the first steps,
//   step() does no file I/O and keeps its buffers; libtorch's own operator temporaries are
//   the only allocations.
// - A bundle exported with policy.prefetch_steps runs its policy queries on one background
//   thread that the runtime owns; step() waits for a query only when it is late. Each such
//   query also allocates its job record and its own copy of the network inputs. With
//   policy.hold_first_query, the first query after reset() or a resume runs there too, and
//   step() commands the qpos it was given until the chunk is due (StepResult::flags unset).
// - Every command is checked against the bundle's safety limits (position bounds and the largest
//   change per step) before it is returned, and so is the rest of the policy's planned chunk;
//   a command outside them is clamped or held as the bundle says (kSafetyLimited, kUnsafePlan).
//
// The robot is the bundle's: RuntimeInfo::joint_names orders qpos and qvel, action_names the
// commands, cameras the frames a learned policy needs. A bundle without joints runs perception
// and the mode switch alone: step() then takes no qpos and returns no command.

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace craft::runtime {

enum class StatusCode : int {
  kOk = 0,
  kInvalidArgument,  ///< a call's arguments are malformed (sizes, null pointers)
  kNotFound,         ///< a bundle file is missing
  kCorrupt,          ///< a checksum, version, name or shape does not match the manifest
  kNotImplemented,   ///< the bundle asks for something this build cannot run yet
  kInternal,         ///< anything else; the message says what
};

struct Status {
  StatusCode code = StatusCode::kOk;
  std::string message;
  bool ok() const { return code == StatusCode::kOk; }
};

/// One camera frame, RGB [height, width, 3] uint8, row-major (any size: the policy resizes).
struct CameraImage {
  const uint8_t* rgb = nullptr;
  int64_t height = 0;
  int64_t width = 0;
};

/// What the robot sensed during the last control period. Pointers must stay valid for the
/// duration of step(); nothing is retained.
struct Observation {
  double time_s = 0.0;          ///< this control step's time (monotonic clock)
  const float* qpos = nullptr;  ///< [joints] joint angles, rad (null for a bundle without joints)
  const float* qvel = nullptr;  ///< [joints] rad/s (may be null)
  /// The length of qpos and qvel, when the caller has it: step() then refuses any other than the
  /// bundle's joint count, naming its joints. -1: not given.
  int64_t num_joints = -1;
  /// The tactile samples received since the previous step, oldest first, each of
  /// RuntimeInfo::tactile_sample_shape ([S, M] values or [S, M, 3] field vectors; the paper's
  /// skin: [2, 5] field magnitudes, µT). n = 0 means none arrived (a late or missing packet).
  const float* tactile = nullptr;
  int64_t tactile_samples = 0;
  /// For bundles with a learned policy: one frame per camera, in RuntimeInfo::cameras order.
  /// A null or empty frame holds the command (kImageMissing).
  const CameraImage* images = nullptr;
  int64_t num_images = 0;
  /// For bundles whose policy is "external" (a scripted or other controller outside the
  /// bundle): that controller's command for this step [action_dim]. Ignored otherwise.
  const float* nominal_action = nullptr;
  /// The length of nominal_action, when the caller has it (checked as num_joints). -1: not given.
  int64_t nominal_action_dim = -1;
  /// The operator's or plant's signal that the driver's torque has been reset; read only
  /// while the runtime awaits it.
  bool torque_reset = false;
  /// For bundles whose recovery is "external": the user's controller has finished its own
  /// recovery (the runtime then awaits the torque reset); read only in Mode::kRecovery.
  bool recovery_done = false;
};

enum class Mode : uint8_t { kPolicy = 0, kRecovery = 1, kAwaitReset = 2 };

/// Bits of StepResult::flags.
enum StepFlag : uint32_t {
  kHeld = 1u << 0,             ///< the command was held at the previous one
  kTactileMissing = 1u << 1,   ///< no tactile samples this step; z kept its last value
  kNonFiniteInput = 1u << 2,   ///< NaN/Inf in qpos, qvel, tactile or the nominal action
  kNonFiniteOutput = 1u << 3,  ///< the estimator or policy produced NaN/Inf; ignored
  kDeadlineMiss = 1u << 4,     ///< step() took longer than RuntimeOptions::deadline_ms
  kImageMissing = 1u << 5,     ///< a camera frame the policy needs was missing
  /// The tactile history is shorter than the estimator's window (the first num_frames frames
  /// after reset() or a resume): z holds no-contact, the policy continues.
  kWarmingUp = 1u << 6,
  // Sensor faults (the bundle's sensor_health; docs/reliability.md). While any is set, z holds,
  // no recovery starts, and the command follows sensor_health.on_fault; once they clear, the
  // tactile history restarts (kWarmingUp).
  kSensorFrozen = 1u << 7,     ///< a channel has repeated one reading for frozen_after_s
  kSensorSaturated = 1u << 8,  ///< a channel has read at its range limit for saturated_after_s
  kSensorMissing = 1u << 9,    ///< no tactile sample for missing_after_s
  kClockFault = 1u << 10,      ///< time_s went back, or jumped by more than clock_jump_s
  kSafeStop = 1u << 11,        ///< on_fault "stop": the command holds until reset()
  /// The command left the bundle's safety limits (a bound, or the largest change per step) and
  /// was clamped into them or held, as the bundle's safety.on_violation says.
  kSafetyLimited = 1u << 12,
  /// An action later in the policy's planned chunk leaves the safety limits: with "hold" the
  /// chunk is dropped and the policy asked anew; with "clamp" each is clamped when its step comes.
  kUnsafePlan = 1u << 13,
};
/// Any of the sensor-fault bits.
constexpr uint32_t kSensorFaults = kSensorFrozen | kSensorSaturated | kSensorMissing | kClockFault;

/// Bits of StepResult::channel_health, one byte per tactile channel (sensor-major: the
/// channel of magnetometer m on sensor s is s * 5 + m).
enum ChannelHealth : uint8_t {
  kChannelFrozen = 1u << 0,
  kChannelSaturated = 1u << 1,
  kChannelMissing = 1u << 2,
};

struct StepResult {
  std::vector<float> action;  ///< [action_dim] commands (sized by load, reused; empty: none)
  Mode mode = Mode::kPolicy;
  std::array<float, 3> z_probabilities{};  ///< estimator softmax: no-contact, success, failure
  std::array<float, 3> z_smoothed{};       ///< after the EMA
  int z = 0;                               ///< confirmed affordance after the duration filter
  uint32_t flags = 0;
  double latency_ms = 0.0;              ///< wall time of this step()
  double perception_ms = 0.0;           ///< of which the tactile transform, estimator and filter
  double policy_ms = 0.0;               ///< of which the learned policy (0 for external policies)
  int64_t recoveries = 0;               ///< recoveries started since reset()
  std::vector<uint8_t> channel_health;  ///< [tactile channels] ChannelHealth bits (sized by load)
};

struct RuntimeOptions {
  int threads = 1;               ///< libtorch intra-op threads for this process
  double deadline_ms = 20.0;     ///< a step slower than this counts as a deadline miss
  bool recovery_enabled = true;  ///< false: failures are reported, the policy keeps driving
  /// Keep freed memory in the process (glibc mallopt, process-wide): a step then reuses the
  /// last step's buffers instead of page-faulting fresh ones. Off when the host process
  /// manages its allocator itself.
  bool tune_allocator = true;
};

/// A camera of the robot the bundle was trained on, with the frame size it was recorded at.
struct CameraSpec {
  std::string name;
  int64_t height = 0;  ///< px
  int64_t width = 0;
};

struct RuntimeInfo {
  std::string bundle_dir;
  int64_t action_dim = 0;  ///< entries of a command; 0 for a bundle without joints
  double control_rate_hz = 0.0;
  double tactile_rate_hz = 0.0;
  std::string estimator;  ///< "cwt_cnn" or "seq_mlp"
  std::string policy;     ///< "external" or "act"
  std::string recovery;   ///< "trajectory" (replayed by the runtime) or "external" (the user's)
  /// What a command outside the safety limits becomes: "clamp", "hold", or "off" (no limits).
  std::string safety;
  std::vector<std::string> cameras;       ///< the images a learned policy needs, in order
  std::vector<std::string> joint_names;   ///< [joints] the entries of qpos and qvel, in order
  std::vector<std::string> action_names;  ///< [action_dim] the entries of a command, in order
  /// Every camera of the robot, in name order (none for a bundle before manifest version 2).
  std::vector<CameraSpec> robot_cameras;
  std::vector<std::string> class_names;
  int64_t tactile_channels = 0;  ///< values per tactile sample (StepResult::channel_health size)
  /// One tactile sample's shape, as the bundle's skin has it: [S, M] or [S, M, 3].
  std::vector<int64_t> tactile_sample_shape;
  std::vector<std::string> tactile_sensor_names;  ///< [S]
  std::string on_sensor_fault;  ///< the bundle's sensor_health.on_fault: hold, continue or stop
};

class Runtime {
 public:
  /// Verifies and loads `bundle_dir` into *out.
  static Status load(const std::string& bundle_dir, const RuntimeOptions& options,
                     std::unique_ptr<Runtime>* out);
  ~Runtime();
  Runtime(const Runtime&) = delete;
  Runtime& operator=(const Runtime&) = delete;

  /// A new episode: clears the tactile history, the filter, the mode and the policy queue.
  Status reset();
  /// One control step; `result` must come from make_result() (or have action sized).
  Status step(const Observation& observation, StepResult* result);
  /// A StepResult with its buffers sized for this bundle.
  StepResult make_result() const;

  const RuntimeInfo& info() const;
  int64_t deadline_misses() const;

 private:
  struct Impl;
  explicit Runtime(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// "policy", "recovery", "await_reset".
const char* mode_name(Mode mode);
/// The name of one StepFlag bit ("held", "tactile_missing", ..., "unsafe_plan"); nullptr for a
/// bit that is not a flag.
const char* step_flag_name(uint32_t flag);

}  // namespace craft::runtime
