// craft.TactileStream: the online mechanoreceptor transform of signals/tactile.h.

#include <pybind11/stl.h>

#include <cmath>
#include <memory>
#include <mutex>
#include <utility>

#include "arrays.h"
#include "bindings.h"
#include "core/config.h"
#include "signals/tactile.h"

namespace craft::python {

namespace {

/// One control step's outputs as numpy arrays (copies: the stream reuses its buffers).
struct TactileOutputs {
  py::array scalograms;
  py::array bandpassed;
  py::array sa_images;
};

/// The skin of `sample_shape` ([S, M] or [S, M, 3]; None: the paper's [2, 5]), with
/// `layout_mm` and `sensor_names` as an episode file gives them.
TactileGeometry stream_geometry(const py::object& sample_shape, const py::object& layout_mm,
                                const py::object& sensor_names) {
  const std::string source = "craft.TactileStream";
  if (sample_shape.is_none() && layout_mm.is_none() && sensor_names.is_none()) {
    return paper_tactile_geometry();
  }
  std::vector<int64_t> shape{kTactileSensors, kMagnetometersPerSensor};
  if (!sample_shape.is_none()) {
    try {
      shape = py::cast<std::vector<int64_t>>(sample_shape);
    } catch (const py::cast_error&) {
      throw py::value_error(source + ": sample_shape: expected a list of ints ([S, M] or " +
                            "[S, M, 3]), found " + std::string(py::repr(sample_shape)));
    }
  }
  NdArray<float> layout;
  if (!layout_mm.is_none()) {
    layout = float_ndarray(layout_mm, "layout_mm");
    require_finite(layout.data.data(), layout.size(), source + ": layout_mm");
  }
  std::vector<std::string> names;
  if (!sensor_names.is_none()) {
    const std::string expected = ": sensor_names: expected a list of str, one per sensor, found ";
    if (py::isinstance<py::str>(sensor_names)) {
      throw py::value_error(source + expected + "the str " + std::string(py::repr(sensor_names)));
    }
    try {
      names = py::cast<std::vector<std::string>>(sensor_names);
    } catch (const py::cast_error&) {
      throw py::value_error(source + expected + std::string(py::repr(sensor_names)));
    }
  }
  return make_tactile_geometry(shape, layout, names, source);
}

class Stream {
 public:
  Stream(const py::object& config, double tactile_rate_hz, const py::object& layout_mm,
         const py::object& sample_shape, const py::object& sensor_names) {
    const std::string source = "craft.TactileStream config";
    signals::TactileTransformConfig parsed;
    try {
      parsed = parse_fields<signals::TactileTransformConfig>(
          JsonFields(json_of(config, "config"), "tactile", source));
      // 0: not given, the config's.
      const double rate = tactile_rate_hz != 0.0 ? tactile_rate_hz : parsed.tactile_rate_hz;
      if (!(rate > 0) || !std::isfinite(rate)) {
        throw py::value_error(
            "craft.TactileStream: tactile_rate_hz: expected the sensor's rate in Hz (> 0, as "
            "tactile_rate_hz= or in the config), found " +
            std::to_string(rate));
      }
      const TactileGeometry geometry = stream_geometry(sample_shape, layout_mm, sensor_names);
      stream_ = std::make_unique<signals::TactileStream>(parsed, rate, geometry);
      sample_shape_ = geometry.sample_shape();
      sample_shape_.insert(sample_shape_.begin(), -1);
    } catch (const Error& e) {
      throw py::value_error(e.what());
    }
  }

  void push(const py::object& samples) {
    const auto s = float_array(samples, "samples");
    if (!has_shape(s, sample_shape_)) {
      const bool vectors = sample_shape_.size() == 4;
      shape_error(s, "samples",
                  "[n, " + std::to_string(sample_shape_[1]) + ", " +
                      std::to_string(sample_shape_[2]) +
                      (vectors ? ", 3] field vectors (uT)" : "] values (uT)"));
    }
    require_finite(s.data(), s.size(), "samples");
    py::gil_scoped_release release;
    const std::lock_guard<std::mutex> lock(mutex_);
    stream_->push(s.data(), s.shape(0));
  }

  TactileOutputs outputs() {
    signals::TactileStepOutput copy;  // the stream reuses out_; the arrays get their own
    {
      py::gil_scoped_release release;
      const std::lock_guard<std::mutex> lock(mutex_);
      stream_->outputs(out_);
      copy = out_;
    }
    return {to_numpy(std::move(copy.scalograms)), to_numpy(std::move(copy.bandpassed)),
            to_numpy(std::move(copy.sa_images))};
  }

  TactileOutputs step(const py::object& samples) {
    push(samples);
    return outputs();
  }

  void reset() {
    py::gil_scoped_release release;
    const std::lock_guard<std::mutex> lock(mutex_);
    stream_->reset();
  }
  int64_t samples_seen() const {
    py::gil_scoped_release release;
    const std::lock_guard<std::mutex> lock(mutex_);
    return stream_->samples_seen();
  }
  int64_t frames_completed() const {
    py::gil_scoped_release release;
    const std::lock_guard<std::mutex> lock(mutex_);
    return stream_->frames_completed();
  }
  py::object config() const {
    return py::module_::import("json").attr("loads")(to_json(stream_->config()).dump());
  }
  std::vector<int64_t> sample_shape() const { return stream_->geometry().sample_shape(); }
  std::vector<std::string> ra_groups() const {
    return stream_->config().ra_group_names(stream_->geometry());
  }
  std::vector<std::string> sa_images() const {
    return stream_->config().sa_image_names(stream_->geometry());
  }

 private:
  std::unique_ptr<signals::TactileStream> stream_;
  std::vector<int64_t> sample_shape_;  ///< [-1] + the skin's sample shape
  signals::TactileStepOutput out_;
  /// One call at a time, out_ with it. Held only with the GIL released, never while waiting for it.
  mutable std::mutex mutex_;
};

}  // namespace

Json json_of(py::handle value, const std::string& name) {
  if (value.is_none()) return Json::object();
  if (!py::isinstance<py::dict>(value)) {
    throw py::value_error(name + ": expected a dict of settings, found " +
                          std::string(py::str(py::type::of(value).attr("__name__"))));
  }
  // numpy scalars and arrays as the numbers they hold; NaN or Inf is no JSON value.
  const py::cpp_function plain([](py::handle o) -> py::object {
    if (py::hasattr(o, "tolist")) return o.attr("tolist")();
    throw py::type_error("not a JSON value: " +
                         std::string(py::str(py::type::of(o).attr("__name__"))));
  });
  std::string text;
  try {
    text = py::str(py::module_::import("json").attr("dumps")(value, py::arg("allow_nan") = false,
                                                             py::arg("default") = plain));
  } catch (const py::error_already_set& e) {
    throw py::value_error(name + ": expected settings of JSON values (numbers, strings, lists), " +
                          "found " + e.what());
  }
  return Json::parse(text);
}

void bind_tactile(py::module_& m) {
  py::class_<TactileOutputs>(m, "TactileOutputs",
                             "One control step of the transform (docs/signals.md).")
      .def_readonly("scalograms", &TactileOutputs::scalograms,
                    "float32 [G * 2 * k, F, W]: channel (group * 2 + band) * k + frame for the G "
                    "RA groups of TactileStream.ra_groups; band 0 = RA1, frame 0 = the oldest of "
                    "the k latest frames, row 0 = low frequency")
      .def_readonly("bandpassed", &TactileOutputs::bandpassed,
                    "float32 [G, 2, L]: RA group, band (RA1, RA2), the last L samples, oldest "
                    "first")
      .def_readonly("sa_images", &TactileOutputs::sa_images,
                    "float32 [I, H, W]: the SA pressure images of TactileStream.sa_images, row 0 "
                    "= ymin");
  py::class_<Stream>(m, "TactileStream",
                     "The streaming mechanoreceptor transform, the runtime's own: push each\n"
                     "control step's new tactile samples, read the RA scalogram stacks, the\n"
                     "band-passed series and the SA images. Equal to `craft transform` on the\n"
                     "same samples.\n\n"
                     "config: a dict of the transform's settings (the \"tactile\" object of a\n"
                     "config file, docs/signals.md); None for the defaults. tactile_rate_hz:\n"
                     "the sensor rate, unless the config has it. sample_shape: one sample's\n"
                     "shape, [S, M] values or [S, M, 3] field vectors (a bundle's\n"
                     "RuntimeInfo.tactile_sample_shape); None for the paper's [2, 5].\n"
                     "layout_mm: [M, 2] (every sensor) or [S, M, 2] taxel positions (x, y) in\n"
                     "mm; None for the default of 1 or 5 taxels. sensor_names: [S] names; None\n"
                     "for sensor_0, sensor_1, ... Raises ValueError for an unknown key, a bad\n"
                     "value or a skin the settings do not fit, with the parser's message.")
      .def(py::init<const py::object&, double, const py::object&, const py::object&,
                    const py::object&>(),
           py::arg("config") = py::none(), py::arg("tactile_rate_hz") = 0.0,
           py::arg("layout_mm") = py::none(), py::arg("sample_shape") = py::none(),
           py::arg("sensor_names") = py::none())
      .def("push", &Stream::push, py::arg("samples"),
           "Appends samples [n] + sample_shape (uT), oldest first; n may be 0.")
      .def("outputs", &Stream::outputs, "The outputs after everything pushed so far.")
      .def("step", &Stream::step, py::arg("samples"), "push(samples), then outputs().")
      .def("reset", &Stream::reset, "Forgets all history (a new episode).")
      .def_property_readonly("samples_seen", &Stream::samples_seen)
      .def_property_readonly("frames_completed", &Stream::frames_completed)
      .def_property_readonly("config", &Stream::config,
                             "The resolved settings, as a dict (with the rate).")
      .def_property_readonly("sample_shape", &Stream::sample_shape,
                             "One sample's shape: [S, M] or [S, M, 3].")
      .def_property_readonly("ra_groups", &Stream::ra_groups,
                             "[G] what each RA channel group holds (\"sensor_0\", \"sensor_0 x\", "
                             "...).")
      .def_property_readonly("sa_images", &Stream::sa_images,
                             "[I] what each SA image shows (a sensor's name, or \"all sensors\").");
}

}  // namespace craft::python
