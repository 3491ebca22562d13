#pragma once
// A bundle's manifest.json as one typed struct with one field table: `craft export` fills it
// and writes it (write_manifest), the runtime, the closed loop and the Python package read it
// (read_manifest), so its schema is written down here and nowhere else (docs/export.md).
//
//   format, format_version, library_version, created_utc, backends
//   models      the estimator's and the policy's files, inputs, outputs and tensor shapes
//   io          the robot (joints, actions, cameras), the rates, the tactile stream and its skin
//   transform   the resolved tactile transform; filter; mode_switch; recovery; sensor_health;
//   safety      the runtime's settings
//   source      the runs it was exported from
//   files       every file's sha256 (bundle.h)

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/config.h"
#include "domain/episode.h"
#include "domain/robot.h"
#include "estimator/online_filter.h"
#include "runtime/bundle.h"
#include "runtime/mode_switch.h"
#include "runtime/safety.h"
#include "runtime/sensor_health.h"
#include "signals/tactile.h"

namespace craft::runtime {

using craft::to_json;

/// A network input or output: its name and shape (-1 for a dimension of any size).
struct TensorSpec {
  std::string name;
  std::vector<int64_t> shape;
  template <class V>
  void fields(V& v) {
    v("name", name);
    v("shape", shape);
  }
};

struct EstimatorEntry {
  std::string type;     ///< "cwt_cnn" or "seq_mlp"
  std::string config;   ///< its resolved config, relative to the bundle
  std::string weights;  ///< named-tensor file; "" in an ONNX-only bundle
  std::string checkpoint;
  int64_t num_params = 0;
  TensorSpec input;  ///< one window: "scalograms" [C, F, W] or "bandpassed" [C, L]
  TensorSpec output;
  TensorShapes tensors;  ///< every weight's shape
  Json onnx;             ///< the ONNX file's entry (docs/export.md); null without one
  template <class V>
  void fields(V& v) {
    v("type", type);
    v("config", config);
    v("weights", weights);
    v("checkpoint", checkpoint);
    v("num_params", num_params);
    v("input", input);
    v("output", output);
    v("tensors", tensors);
    v("onnx", onnx);
  }
};

/// "external": commands come from a controller outside the bundle and the runtime adds
/// perception, the mode switch, recovery and the safety limits; "act": an ACT/CACT policy.
struct PolicyEntry {
  std::string type = "external";
  std::string description;
  std::string config;  ///< "act": the policy's resolved config, relative to the bundle
  std::string weights;
  std::string checkpoint;
  int64_t num_params = 0;
  std::vector<std::string> cameras;  ///< the frames a step needs, in order
  Json inputs = Json::array();       ///< each input's name and shape (and a camera's crop)
  TensorSpec output;
  // How chunks become actions (the policy config's "policy"), for readers without the config.
  int64_t chunk_size = 0;
  bool temporal_ensemble = false;
  int64_t n_action_steps = 0;
  int64_t prefetch_steps = 0;
  bool hold_first_query = false;
  std::string action_frame;
  TensorShapes tensors;
  std::string run;  ///< the policy run it came from
  Json onnx;
  template <class V>
  void fields(V& v) {
    v("type", type);
    v("description", description);
    v("config", config);
    v("weights", weights);
    v("checkpoint", checkpoint);
    v("num_params", num_params);
    v("cameras", cameras);
    v("inputs", inputs);
    v("output", output);
    v("chunk_size", chunk_size);
    v("temporal_ensemble", temporal_ensemble);
    v("n_action_steps", n_action_steps);
    v("prefetch_steps", prefetch_steps);
    v("hold_first_query", hold_first_query);
    v("action_frame", action_frame);
    v("tensors", tensors);
    v("run", run);
    v("onnx", onnx);
  }
  bool learned() const { return type != "external"; }
};

struct BundleModels {
  EstimatorEntry estimator;
  PolicyEntry policy;
  template <class V>
  void fields(V& v) {
    v("estimator", estimator);
    v("policy", policy);
  }
};

struct TactileIo {
  std::string name = "tactile";
  std::vector<int64_t> shape;  ///< [-1, S, M] or [-1, S, M, 3]
  std::string units;
  TactileGeometry geometry = paper_tactile_geometry();  ///< the skin the estimator trained on
  template <class V>
  void fields(V& v) {
    v("name", name);
    v("shape", shape);
    v("units", units);
    v("geometry", geometry);
  }
};

struct BundleIo {
  /// The joints a step takes (qpos, qvel) and the action entries it returns, in order, and the
  /// robot's cameras. No joints: a perception-only bundle (no qpos, no command).
  RobotDescription robot;
  double control_rate_hz = kDefaultControlRateHz;
  double tactile_rate_hz = 0.0;
  TactileIo tactile;
  std::vector<std::string> classes = affordance_names();
  template <class V>
  void fields(V& v) {
    v("robot", robot);
    v("control_rate_hz", control_rate_hz);
    v("tactile_rate_hz", tactile_rate_hz);
    v("tactile", tactile);
    v("classes", classes);
  }
};

/// What the runtime does in the recovery mode.
enum class RecoveryKind : uint8_t {
  kTrajectory,  ///< replay the bundle's trajectory (runtime/recovery.h)
  /// Hold the last command: the user's controller runs its own recovery (the mode tells it
  /// when) and reports it done (Observation::recovery_done).
  kExternal,
};
constexpr std::array<EnumName<RecoveryKind>, 2> enum_names(RecoveryKind) {
  return {{{RecoveryKind::kTrajectory, "trajectory"}, {RecoveryKind::kExternal, "external"}}};
}

struct RecoveryEntry {
  RecoveryKind type = RecoveryKind::kTrajectory;
  std::string file;    ///< the trajectory, relative to the bundle ("trajectory")
  std::string source;  ///< where export took it from
  template <class V>
  void fields(V& v) {
    v("type", type);
    v("file", file);
    v("source", source);
  }
};

struct BundleSource {
  std::string estimator_run;
  std::string policy_run;  ///< "" for an external policy
  Json run;                ///< the estimator run's run.json
  std::vector<std::string> overrides;
  template <class V>
  void fields(V& v) {
    v("estimator_run", estimator_run);
    v("policy_run", policy_run);
    v("run", run);
    v("overrides", overrides);
  }
};

struct BundleManifest {
  std::string format = kBundleFormat;
  int format_version = kBundleFormatVersion;
  std::string library_version;
  std::string created_utc;
  /// What the networks come as: "libtorch" (the C++ runtime runs it) and/or "onnx".
  std::vector<std::string> backends = {"libtorch"};
  BundleModels models;
  BundleIo io;
  signals::TactileTransformConfig transform;  ///< the estimator's, resolved at the rate
  estimator::OnlineFilterConfig filter;
  ModeSwitchConfig mode_switch;
  RecoveryEntry recovery;
  SensorHealthConfig sensor_health;
  SafetyConfig safety;
  BundleSource source;
  std::map<std::string, std::string> files;  ///< relative path -> sha256
  template <class V>
  void fields(V& v) {
    v("format", format);
    v("format_version", format_version);
    v("library_version", library_version);
    v("created_utc", created_utc);
    v("backends", backends);
    v("models", models);
    v("io", io);
    v("transform", transform);
    v("filter", filter);
    v("mode_switch", mode_switch);
    v("recovery", recovery);
    v("sensor_health", sensor_health);
    v("safety", safety);
    v("source", source);
    v("files", files);
  }
  /// Error "<source>: <field>: expected ..., found ..." for a robot, skin, filter, mode switch,
  /// sensor-health or safety setting that cannot be used.
  void validate(const std::string& source = "") const;
  bool has_backend(const std::string& name) const;
};

/// Verifies the bundle (bundle.h verify_bundle: format, version, checksums) and parses its
/// manifest; a version-1 manifest (before the robot was data) is read as its version-2
/// equivalent. Error naming the manifest and the field.
BundleManifest read_manifest(const std::string& dir);

/// Writes `manifest` to dir/manifest.json atomically with the format, the version, this
/// library's version, the time and the sha256 of each of `files` (relative to dir).
void write_manifest(const std::string& dir, BundleManifest manifest,
                    const std::vector<std::string>& files);

}  // namespace craft::runtime
