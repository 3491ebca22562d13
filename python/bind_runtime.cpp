// craft.Runtime: the robot runtime of include/craft/runtime.h, stepped from Python. It includes
// that header alone, as a robot's control process would.

#include <pybind11/stl.h>

#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "arrays.h"
#include "bindings.h"
#include "craft/runtime.h"

namespace craft::python {

namespace {

namespace rt = craft::runtime;

/// A failed Status as the Python exception its code means.
[[noreturn]] void raise_status(const rt::Status& status) {
  switch (status.code) {
    case rt::StatusCode::kInvalidArgument:
      throw py::value_error(status.message);
    case rt::StatusCode::kNotFound:
    case rt::StatusCode::kCorrupt:
    case rt::StatusCode::kNotImplemented: {
      static const char* const codes[] = {"ok",      "invalid_argument", "not_found",
                                          "corrupt", "not_implemented",  "internal"};
      py::object error = exceptions().bundle_error(status.message);
      error.attr("code") = codes[static_cast<int>(status.code)];
      PyErr_SetObject(exceptions().bundle_error.ptr(), error.ptr());
      throw py::error_already_set();
    }
    default:
      PyErr_SetString(exceptions().error.ptr(), status.message.c_str());
      throw py::error_already_set();
  }
}

/// What one step() returned. It keeps the C++ values and makes the Python ones when they are
/// read: a step creates one object, not a dozen, and one after a cache-flushing policy query
/// costs less (docs/benchmarks.md, "Python").
struct Result {
  rt::StepResult values;
  py::array action() const {
    return copy_to_numpy(values.action.data(), {static_cast<int64_t>(values.action.size())});
  }
  py::array probabilities() const { return copy_to_numpy(values.z_probabilities.data(), {3}); }
  py::array smoothed() const { return copy_to_numpy(values.z_smoothed.data(), {3}); }
  py::array channel_health() const {
    return copy_to_numpy(values.channel_health.data(),
                         {static_cast<int64_t>(values.channel_health.size())});
  }
  py::list flags() const {
    py::list names;
    for (uint32_t bit = 1; bit != 0 && bit <= values.flags; bit <<= 1) {
      if ((values.flags & bit) != 0 && rt::step_flag_name(bit) != nullptr) {
        names.append(rt::step_flag_name(bit));
      }
    }
    return names;
  }
};

class Runtime {
 public:
  Runtime(const py::object& bundle_path, int threads, double deadline_ms, bool recovery) {
    const auto bundle_dir =
        py::module_::import("os").attr("fspath")(bundle_path).cast<std::string>();
    rt::RuntimeOptions options;
    options.threads = threads;
    options.deadline_ms = deadline_ms;
    options.recovery_enabled = recovery;
    rt::Status status;
    {
      py::gil_scoped_release release;
      status = rt::Runtime::load(bundle_dir, options, &runtime_);
    }
    if (!status.ok()) raise_status(status);
    result_ = runtime_->make_result();
    const auto& info = runtime_->info();
    joints_shape_ = names_shape(info.joint_names, "joints");
    actions_shape_ = names_shape(info.action_names, "actions");
    tactile_sample_shape_ = info.tactile_sample_shape;
    tactile_sample_shape_.insert(tactile_sample_shape_.begin(), -1);
    tactile_shape_ =
        "[n, " + shape_string(info.tactile_sample_shape).substr(1) + " (the bundle's skin, uT)";
    for (const auto& camera : info.cameras) {
      camera_keys_.push_back(py::str(camera));
      camera_names_.push_back("images['" + camera + "']");
    }
  }

  void reset() {
    rt::Status status;
    {
      py::gil_scoped_release release;
      const std::lock_guard<std::mutex> lock(mutex_);
      status = runtime_->reset();
    }
    if (!status.ok()) raise_status(status);
  }

  Result step(double time_s, const py::object& qpos, const py::object& qvel,
              const py::object& tactile, const py::object& images, const py::object& nominal_action,
              bool torque_reset, bool recovery_done);

  const rt::RuntimeInfo& info() const { return runtime_->info(); }
  int64_t deadline_misses() {
    py::gil_scoped_release release;
    const std::lock_guard<std::mutex> lock(mutex_);
    return runtime_->deadline_misses();
  }

 private:
  /// "[7] (the bundle's joints: j1, j2, j3, j4, j5, j6, gripper)": what a joint or command
  /// vector must be.
  static std::string names_shape(const std::vector<std::string>& names, const char* what) {
    std::string text = "[" + std::to_string(names.size()) + "] (the bundle's " + what + ":";
    for (const std::string& name : names) text += " " + name + (&name == &names.back() ? "" : ",");
    return text + (names.empty() ? " none)" : ")");
  }
  /// float32 of `value` shaped [names.size()]; ValueError naming `name`, the expected size and
  /// the bundle's names for another shape or dtype.
  py::array_t<float, py::array::c_style> vector_of(py::handle value, const char* name, size_t size,
                                                   const std::string& shape) const {
    auto a = float_array(value, name);
    if (!has_shape(a, {static_cast<int64_t>(size)})) shape_error(a, name, shape);
    return a;
  }
  /// The frames of `images` in info.cameras order, into `out`; `keep` holds their arrays.
  void set_images(py::handle images, std::vector<rt::CameraImage>& out,
                  std::vector<py::array_t<uint8_t, py::array::c_style>>& keep) const;
  void check_frame_sequence(py::handle images, size_t count) const;

  std::unique_ptr<rt::Runtime> runtime_;
  rt::StepResult result_;
  // What a step's checks need, made once: messages are built only for a refusal.
  std::string joints_shape_, actions_shape_, tactile_shape_;
  std::vector<int64_t> tactile_sample_shape_;  ///< [-1, S, M(, 3)]
  std::vector<py::object> camera_keys_;
  std::vector<std::string> camera_names_;
  std::mutex mutex_;  ///< one step() or reset() at a time per runtime, and result_ with it
};

/// images: a mapping by camera name or a sequence in info.cameras order, each uint8 [H, W, 3]. A
/// mapping may hold cameras the bundle does not use (a robot passes all it has); a camera the
/// bundle needs that is missing (or None) holds the command, flagged image_missing.
void Runtime::set_images(py::handle images, std::vector<rt::CameraImage>& out,
                         std::vector<py::array_t<uint8_t, py::array::c_style>>& keep) const {
  const size_t count = camera_keys_.size();
  out.assign(count, rt::CameraImage{});
  if (images.is_none()) return;
  const bool by_name = PyMapping_Check(images.ptr()) && !PySequence_Check(images.ptr());
  if (!by_name) check_frame_sequence(images, count);
  keep.reserve(count);
  for (size_t i = 0; i < count; ++i) {
    py::object frame;
    if (by_name) {
      if (PyMapping_HasKey(images.ptr(), camera_keys_[i].ptr())) {
        frame = images[camera_keys_[i]];
      }
    } else {
      frame = images[py::int_(i)];
    }
    if (!frame || frame.is_none()) continue;  // missing: the runtime holds (image_missing)
    keep.push_back(uint8_array(frame, camera_names_[i]));
    if (!has_shape(keep.back(), {-1, -1, 3})) {
      shape_error(keep.back(), camera_names_[i], "[H, W, 3] RGB");
    }
    out[i] = {keep.back().data(), keep.back().shape(0), keep.back().shape(1)};
  }
}

/// A list or tuple of `count` frames; ValueError for a str, bytes, another type or length.
void Runtime::check_frame_sequence(py::handle images, size_t count) const {
  const bool sequence = PySequence_Check(images.ptr()) && !PyUnicode_Check(images.ptr()) &&
                        !PyBytes_Check(images.ptr());
  if (!sequence) {
    throw py::value_error(
        "images: expected a dict by camera name or a sequence of frames in "
        "info.cameras order, found " +
        std::string(py::str(py::type::of(images).attr("__name__"))));
  }
  if (py::len(images) != count) {
    throw py::value_error("images: expected " + std::to_string(count) +
                          " frames (the bundle's cameras, in info.cameras order), found " +
                          std::to_string(py::len(images)));
  }
}

Result Runtime::step(double time_s, const py::object& qpos, const py::object& qvel,
                     const py::object& tactile, const py::object& images,
                     const py::object& nominal_action, bool torque_reset, bool recovery_done) {
  rt::Observation obs;
  obs.time_s = time_s;
  const size_t joints = info().joint_names.size();
  py::array_t<float, py::array::c_style> q, qv, samples, nominal;
  if (!qpos.is_none()) {
    obs.qpos = (q = vector_of(qpos, "qpos", joints, joints_shape_)).data();
  } else if (joints > 0) {
    throw py::value_error("qpos: expected " + joints_shape_ + ", found None");
  }
  if (!qvel.is_none()) obs.qvel = (qv = vector_of(qvel, "qvel", joints, joints_shape_)).data();
  if (!nominal_action.is_none()) {
    nominal =
        vector_of(nominal_action, "nominal_action", info().action_names.size(), actions_shape_);
    obs.nominal_action = nominal.data();
  }
  if (!tactile.is_none()) {
    samples = float_array(tactile, "tactile");
    if (!has_shape(samples, tactile_sample_shape_)) {
      shape_error(samples, "tactile", tactile_shape_);
    }
    obs.tactile = samples.data();
    obs.tactile_samples = samples.shape(0);
  }
  std::vector<py::array_t<uint8_t, py::array::c_style>> frames;
  std::vector<rt::CameraImage> camera_images;
  set_images(images, camera_images, frames);
  obs.images = camera_images.data();
  obs.num_images = static_cast<int64_t>(camera_images.size());
  obs.torque_reset = torque_reset;
  obs.recovery_done = recovery_done;
  rt::Status status;
  Result r;
  {
    py::gil_scoped_release release;
    const std::lock_guard<std::mutex> lock(mutex_);
    status = runtime_->step(obs, &result_);
    if (status.ok()) r.values = result_;
  }
  if (!status.ok()) raise_status(status);
  return r;
}

constexpr const char* kRuntimeDoc =
    R"(The robot runtime: a bundle from `craft export`, stepped once per control period.

Runtime(bundle_dir, threads=1, deadline_ms=20.0, recovery=True) verifies the bundle's
checksums and loads it. threads: libtorch intra-op threads; deadline_ms: a slower step
counts as a deadline miss; recovery=False reports failures but lets the policy drive.

Raises craft.BundleError (with .code 'not_found', 'corrupt' or 'not_implemented') for a
missing, tampered or incompatible bundle, and ValueError for bad options.

Call reset() at the start of an episode, then step() each control period. step() releases
the GIL; one Runtime steps one call at a time, and separate Runtimes run in parallel
threads.)";

constexpr const char* kStepDoc = R"(One control step; returns a StepResult.

time_s: this step's time on a monotonic clock, s.
qpos: [joints] joint angles, rad, float32 or float64, in info.joint_names order (None for a
    bundle without joints).
qvel: [joints] rad/s, or None.
tactile: [n] + info.tactile_sample_shape (uT), the samples received since the last step,
    oldest first; None or n = 0 when none arrived (flags 'tactile_missing').
images: for a learned policy, one uint8 [H, W, 3] RGB frame per camera, as a dict by
    name or a sequence in info.cameras order (a missing frame holds the command).
nominal_action: for an 'external' policy, that controller's command [action_dim], in
    info.action_names order.
torque_reset: the operator's signal that the torque was reset (read in 'await_reset').
recovery_done: for an 'external' recovery (info.recovery), your controller finished its own
    recovery (read in 'recovery').

Raises ValueError for a wrong dtype or shape. Non-finite values do not raise: the runtime
holds the command and reports 'non_finite_input' in StepResult.flags, as on the robot.)";

}  // namespace

void bind_runtime(py::module_& m) {
  py::class_<rt::CameraSpec>(m, "CameraSpec", "A camera of the bundle's robot.")
      .def_readonly("name", &rt::CameraSpec::name)
      .def_readonly("height", &rt::CameraSpec::height, "px, as recorded")
      .def_readonly("width", &rt::CameraSpec::width)
      .def("__repr__", [](const rt::CameraSpec& c) {
        return "<CameraSpec " + c.name + " " + std::to_string(c.height) + "x" +
               std::to_string(c.width) + ">";
      });
  py::class_<rt::RuntimeInfo>(m, "RuntimeInfo", "What a loaded bundle is (Runtime.info).")
      .def_readonly("bundle_dir", &rt::RuntimeInfo::bundle_dir)
      .def_readonly("action_dim", &rt::RuntimeInfo::action_dim)
      .def_readonly("control_rate_hz", &rt::RuntimeInfo::control_rate_hz)
      .def_readonly("tactile_rate_hz", &rt::RuntimeInfo::tactile_rate_hz)
      .def_readonly("estimator", &rt::RuntimeInfo::estimator, "'cwt_cnn' or 'seq_mlp'")
      .def_readonly("policy", &rt::RuntimeInfo::policy, "'external' or 'act'")
      .def_readonly("cameras", &rt::RuntimeInfo::cameras,
                    "the images a learned policy needs, in order")
      .def_readonly("joint_names", &rt::RuntimeInfo::joint_names,
                    "the entries of qpos and qvel, in order")
      .def_readonly("action_names", &rt::RuntimeInfo::action_names,
                    "the entries of a command (StepResult.action, nominal_action), in order")
      .def_readonly("robot_cameras", &rt::RuntimeInfo::robot_cameras,
                    "every camera of the robot with its recorded frame size")
      .def_readonly("recovery", &rt::RuntimeInfo::recovery,
                    "'trajectory' (the runtime replays it) or 'external' (yours)")
      .def_readonly("safety", &rt::RuntimeInfo::safety,
                    "a command outside the safety limits is 'clamp'ed or 'hold'; 'off': none")
      .def_readonly("class_names", &rt::RuntimeInfo::class_names)
      .def_readonly("tactile_channels", &rt::RuntimeInfo::tactile_channels,
                    "values per tactile sample (S sensors x M taxels x axes)")
      .def_readonly("tactile_sample_shape", &rt::RuntimeInfo::tactile_sample_shape,
                    "one tactile sample's shape: [S, M] or [S, M, 3]")
      .def_readonly("tactile_sensor_names", &rt::RuntimeInfo::tactile_sensor_names)
      .def_readonly("on_sensor_fault", &rt::RuntimeInfo::on_sensor_fault,
                    "'hold', 'continue' or 'stop'")
      .def("__repr__", [](const rt::RuntimeInfo& i) {
        return "<RuntimeInfo " + i.bundle_dir + ": estimator " + i.estimator + ", policy " +
               i.policy + ", " + std::to_string(i.joint_names.size()) + " joints, " +
               std::to_string(i.action_dim) + " actions at " + std::to_string(i.control_rate_hz) +
               " Hz>";
      });
  py::class_<Result>(m, "StepResult", "What one Runtime.step() returned.")
      .def_property_readonly("action", &Result::action,
                             "float32 [action_dim] commands, in info.action_names order")
      .def_property_readonly(
          "mode", [](const Result& r) { return rt::mode_name(r.values.mode); },
          "'policy', 'recovery' or 'await_reset'")
      .def_property_readonly(
          "z", [](const Result& r) { return r.values.z; },
          "confirmed affordance: 0 no-contact, 1 success, 2 failure")
      .def_property_readonly("z_probabilities", &Result::probabilities,
                             "float32 [3] estimator softmax: no-contact, success, failure")
      .def_property_readonly("z_smoothed", &Result::smoothed, "float32 [3] after the EMA")
      .def_property_readonly("flags", &Result::flags,
                             "names of the step's flags: held, tactile_missing, "
                             "non_finite_input, non_finite_output, deadline_miss, image_missing, "
                             "warming_up, sensor_frozen, sensor_saturated, sensor_missing, "
                             "clock_fault, safe_stop, safety_limited, unsafe_plan")
      .def_property_readonly(
          "latency_ms", [](const Result& r) { return r.values.latency_ms; },
          "wall time of the C++ step()")
      .def_property_readonly("perception_ms",
                             [](const Result& r) { return r.values.perception_ms; })
      .def_property_readonly("policy_ms", [](const Result& r) { return r.values.policy_ms; })
      .def_property_readonly(
          "recoveries", [](const Result& r) { return r.values.recoveries; },
          "recoveries started since reset()")
      .def_property_readonly("channel_health", &Result::channel_health,
                             "uint8 [tactile_channels]: bit 0 frozen, 1 saturated, 2 missing")
      .def("__repr__", [](const Result& r) {
        return std::string("<StepResult mode ") + rt::mode_name(r.values.mode) + ", z " +
               std::to_string(r.values.z) + ", flags " + std::to_string(r.values.flags) + ">";
      });
  py::class_<Runtime>(m, "Runtime", kRuntimeDoc)
      .def(py::init<const py::object&, int, double, bool>(), py::arg("bundle_dir"),
           py::arg("threads") = 1, py::arg("deadline_ms") = 20.0, py::arg("recovery") = true)
      .def("reset", &Runtime::reset,
           "A new episode: clears the tactile history, the filter, the mode and the policy "
           "queue.")
      .def("step", &Runtime::step, py::arg("time_s"), py::arg("qpos") = py::none(),
           py::arg("qvel") = py::none(), py::arg("tactile") = py::none(),
           py::arg("images") = py::none(), py::arg("nominal_action") = py::none(),
           py::arg("torque_reset") = false, py::arg("recovery_done") = false, kStepDoc)
      .def_property_readonly("info", &Runtime::info, py::return_value_policy::reference_internal)
      .def_property_readonly("deadline_misses", &Runtime::deadline_misses);
}

}  // namespace craft::python
