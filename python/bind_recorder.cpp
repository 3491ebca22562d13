// craft.Recorder: the episode recorder of include/craft/recorder.h, fed from Python threads. The
// appends copy their arrays and release the GIL while they queue them.

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "arrays.h"
#include "bindings.h"
#include "craft/recorder.h"

namespace craft::python {

namespace {

namespace rec = craft::recorder;

void check(const rec::Status& status) {
  if (status.ok()) return;
  if (status.code == rec::StatusCode::kInvalidArgument) throw py::value_error(status.message);
  PyErr_SetString(exceptions().error.ptr(), status.message.c_str());
  throw py::error_already_set();
}

rec::Outcome outcome_of(const std::string& name) {
  if (name == "success") return rec::Outcome::kSuccess;
  if (name == "failure") return rec::Outcome::kFailure;
  if (name.empty() || name == "unknown") return rec::Outcome::kUnknown;
  throw py::value_error("outcome: expected \"success\", \"failure\" or None, found \"" + name +
                        "\"");
}

/// call() with the GIL released: the recorder may wait for its writer.
template <class Call>
rec::Status released(Call call) {
  py::gil_scoped_release release;
  return call();
}

py::array_t<float, py::array::c_style | py::array::forcecast> floats(const py::object& value,
                                                                     const char* name,
                                                                     int64_t count) {
  auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(value);
  if (!a || a.size() != count) {
    throw py::value_error(std::string(name) + ": expected " + std::to_string(count) +
                          " numbers, found " + (a ? std::to_string(a.size()) : "a non-array"));
  }
  return a;
}

class Recorder {
 public:
  Recorder(const py::object& path, const std::vector<std::string>& joint_names,
           const std::vector<std::string>& action_names, const py::dict& cameras,
           const py::object& skin, double control_rate_hz, const std::string& task,
           double flush_interval_s, int image_gzip_level) {
    rec::Robot robot;
    robot.joint_names = joint_names;
    robot.action_names = action_names;
    for (const auto& item : cameras) {
      const auto size = item.second.cast<std::pair<int64_t, int64_t>>();
      robot.cameras.push_back({py::str(item.first), size.first, size.second});
    }
    if (!skin.is_none()) skin_ = skin_of(skin.cast<py::dict>());
    rec::RecorderOptions options;
    options.control_rate_hz = control_rate_hz;
    options.task = task;
    options.flush_interval_s = flush_interval_s;
    options.image_gzip_level = image_gzip_level;
    joints_ = static_cast<int64_t>(joint_names.size());
    actions_ = action_names.empty() ? joints_ : static_cast<int64_t>(action_names.size());
    for (const auto& c : robot.cameras) cameras_.push_back(c);
    const std::string file = py::str(py::module_::import("os").attr("fspath")(path));
    std::unique_ptr<rec::Recorder> opened;
    check(rec::Recorder::open(file, robot, skin_, options, &opened));
    recorder_ = std::move(opened);
  }

  void append_tactile(const py::object& times_s, const py::object& values) {
    auto t = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(times_s);
    if (!t || t.ndim() != 1) throw py::value_error("times_s: expected an array [n] of seconds");
    if (skin_.sensors == 0) throw py::value_error("append_tactile: the recording has no skin");
    const int64_t per_sample = skin_.sensors * skin_.taxels * skin_.axes;
    const auto v = floats(values, "values", t.size() * per_sample);
    const std::shared_ptr<rec::Recorder> recorder = live();
    check(released([&] { return recorder->append_tactile(t.data(), v.data(), t.size()); }));
  }

  void append_step(double time_s, const py::object& qpos, const py::object& qvel,
                   const py::object& action) {
    const auto q = floats(qpos, "qpos", joints_);
    const auto dq = floats(qvel, "qvel", joints_);
    const auto a = floats(action, "action", actions_);
    const std::shared_ptr<rec::Recorder> recorder = live();
    check(released([&] { return recorder->append_step(time_s, q.data(), dq.data(), a.data()); }));
  }

  void append_frame(const std::string& camera, double time_s, const py::object& rgb) {
    int64_t index = 0;
    while (index < static_cast<int64_t>(cameras_.size()) &&
           cameras_[static_cast<size_t>(index)].name != camera) {
      ++index;
    }
    if (index == static_cast<int64_t>(cameras_.size())) {
      throw py::value_error("camera '" + camera + "': not a camera of this recording");
    }
    const auto& c = cameras_[static_cast<size_t>(index)];
    const auto frame = uint8_array(rgb, "rgb");
    require_shape(frame, {c.height, c.width, 3}, "rgb", "[H, W, 3] uint8 as the camera");
    const std::shared_ptr<rec::Recorder> recorder = live();
    check(released([&] { return recorder->append_frame(index, time_s, frame.data()); }));
  }

  py::dict close(const py::object& outcome, const py::object& labels,
                 const std::string& labels_source, const py::dict& attributes) {
    rec::Closing closing;
    closing.outcome = outcome_of(outcome.is_none() ? "" : outcome.cast<std::string>());
    if (!labels.is_none()) {
      const auto l =
          py::array_t<int64_t, py::array::c_style | py::array::forcecast>::ensure(labels);
      if (!l) throw py::value_error("labels: expected an integer array [T]");
      for (int64_t i = 0; i < l.size(); ++i) {
        const int64_t v = l.data()[i];
        if (v < 0 || v > 2) {
          throw py::value_error(
              "labels: expected 0 (no-contact), 1 (success) or 2 (failure), "
              "found " +
              std::to_string(v) + " at [" + std::to_string(i) + "]");
        }
        closing.labels.push_back(static_cast<uint8_t>(v));
      }
    }
    closing.labels_source = labels_source;
    for (const auto& item : attributes) {
      closing.attributes.emplace_back(py::str(item.first), py::str(item.second));
    }
    rec::RecordingReport report;
    const std::shared_ptr<rec::Recorder> recorder = live();
    const rec::Status status = released([&] { return recorder->close(closing, &report); });
    recorder_.reset();
    check(status);
    return report_dict(report);
  }

  std::string path() const { return recorder_ ? recorder_->path() : ""; }

 private:
  /// The recorder, kept alive by the caller's copy while the GIL is released.
  std::shared_ptr<rec::Recorder> live() const {
    if (!recorder_) {
      PyErr_SetString(exceptions().error.ptr(), "the recorder is closed");
      throw py::error_already_set();
    }
    return recorder_;
  }

  static rec::Skin skin_of(const py::dict& d) {
    rec::Skin skin;
    skin.sensors = d["sensors"].cast<int64_t>();
    skin.taxels = d["taxels"].cast<int64_t>();
    skin.axes = d.contains("axes") ? d["axes"].cast<int64_t>() : 1;
    skin.rate_hz = d["rate_hz"].cast<double>();
    if (d.contains("names")) skin.names = d["names"].cast<std::vector<std::string>>();
    if (d.contains("layout_mm")) {
      const auto l =
          py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(d["layout_mm"]);
      skin.layout_mm.assign(l.data(), l.data() + l.size());
    }
    return skin;
  }

  static py::dict report_dict(const rec::RecordingReport& r) {
    py::dict d;
    d["steps"] = r.steps;
    d["duration_s"] = r.duration_s;
    py::list streams;
    for (const auto& s : r.streams) {
      py::dict one;
      one["name"] = s.name;
      one["samples"] = s.samples;
      one["first_s"] = s.first_s;
      one["last_s"] = s.last_s;
      one["largest_gap_s"] = s.largest_gap_s;
      one["refused"] = s.refused;
      one["jumps"] = s.jumps;
      one["stopped_before_end_s"] = s.stopped_before_end_s;
      streams.append(one);
    }
    d["streams"] = streams;
    d["frames_repeated"] = r.frames_repeated;
    d["frames_skipped"] = r.frames_skipped;
    d["peak_queued_bytes"] = r.peak_queued_bytes;
    d["waits"] = r.waits;
    d["warnings"] = r.warnings;
    return d;
  }

  std::shared_ptr<rec::Recorder> recorder_;  ///< shared: an append may outlive a close
  rec::Skin skin_;
  int64_t joints_ = 0;
  int64_t actions_ = 0;
  std::vector<rec::Camera> cameras_;
};

constexpr const char* kRecorderDoc = R"(Records one episode file while the robot runs.

Recorder(path, joint_names, action_names=[], cameras={}, skin=None, control_rate_hz=50.0,
task="", flush_interval_s=0.5, image_gzip_level=1) creates the file. cameras maps a name to
(height, width); skin is a dict with sensors, taxels, axes (1 or 3), rate_hz and optionally names
and layout_mm. Append each stream as it arrives, from any thread: append_tactile(times_s [n],
values [n, S, M] or [n, S, M, 3]), append_step(time_s, qpos [D], qvel [D], action [A]),
append_frame(camera, time_s, rgb [H, W, 3] uint8). close(outcome="success"|"failure"|None,
labels=None, labels_source="", attributes={}) finishes the file and returns its report (steps,
streams, warnings). A time at or before its stream's last raises ValueError and is not kept.
Used as a context manager, leaving the block closes with an unknown outcome.)";

}  // namespace

void bind_recorder(py::module_& m) {
  py::class_<Recorder>(m, "Recorder", kRecorderDoc)
      .def(py::init<const py::object&, const std::vector<std::string>&,
                    const std::vector<std::string>&, const py::dict&, const py::object&, double,
                    const std::string&, double, int>(),
           py::arg("path"), py::arg("joint_names"),
           py::arg("action_names") = std::vector<std::string>{}, py::arg("cameras") = py::dict(),
           py::arg("skin") = py::none(), py::arg("control_rate_hz") = 50.0, py::arg("task") = "",
           py::arg("flush_interval_s") = 0.5, py::arg("image_gzip_level") = 1)
      .def("append_tactile", &Recorder::append_tactile, py::arg("times_s"), py::arg("values"))
      .def("append_step", &Recorder::append_step, py::arg("time_s"), py::arg("qpos"),
           py::arg("qvel"), py::arg("action"))
      .def("append_frame", &Recorder::append_frame, py::arg("camera"), py::arg("time_s"),
           py::arg("rgb"))
      .def("close", &Recorder::close, py::arg("outcome") = py::none(),
           py::arg("labels") = py::none(), py::arg("labels_source") = "",
           py::arg("attributes") = py::dict())
      .def_property_readonly("path", &Recorder::path)
      .def("__enter__", [](py::object self) { return self; })
      .def("__exit__", [](Recorder& self, py::args) {
        if (!self.path().empty()) self.close(py::none(), py::none(), "", py::dict());
      });
}

}  // namespace craft::python
