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

class Stream {
 public:
  Stream(const py::object& config, double tactile_rate_hz, const py::object& layout_mm) {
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
      TactileGeometry geometry = paper_tactile_geometry();
      if (!layout_mm.is_none()) {
        const NdArray<float> layout = float_ndarray(layout_mm, "layout_mm");
        require_finite(layout.data.data(), layout.size(), "craft.TactileStream: layout_mm");
        if (layout.shape != std::vector<int64_t>{kMagnetometersPerSensor, 2}) {
          throw py::value_error("craft.TactileStream: layout_mm: expected [" +
                                std::to_string(kMagnetometersPerSensor) + ", 2] (x, y) mm, found " +
                                shape_string(layout.shape));
        }
        geometry.layout_mm = layout.data;  // both pads alike
        geometry.layout_mm.insert(geometry.layout_mm.end(), layout.data.begin(), layout.data.end());
      }
      stream_ = std::make_unique<signals::TactileStream>(parsed, rate, geometry);
    } catch (const Error& e) {
      throw py::value_error(e.what());
    }
  }

  void push(const py::object& samples) {
    const auto s = float_array(samples, "samples");
    require_shape(s, {-1, kTactileSensors, kMagnetometersPerSensor}, "samples",
                  "[n, " + std::to_string(kTactileSensors) + ", " +
                      std::to_string(kMagnetometersPerSensor) + "] field magnitude (uT)");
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

 private:
  std::unique_ptr<signals::TactileStream> stream_;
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
                    "float32 [2 * 2 * k, F, W]: channel (sensor * 2 + band) * k + frame; band 0 "
                    "= RA1, frame 0 = the oldest of the k latest frames, row 0 = low frequency")
      .def_readonly("bandpassed", &TactileOutputs::bandpassed,
                    "float32 [2, 2, L]: sensor, band (RA1, RA2), the last L samples, oldest "
                    "first")
      .def_readonly("sa_images", &TactileOutputs::sa_images,
                    "float32 [2, H, W]: the SA pressure image per sensor, row 0 = ymin");
  py::class_<Stream>(m, "TactileStream",
                     "The streaming mechanoreceptor transform, the runtime's own: push each\n"
                     "control step's new tactile samples, read the RA scalogram stacks, the\n"
                     "band-passed series and the SA images. Equal to `craft transform` on the\n"
                     "same samples.\n\n"
                     "config: a dict of the transform's settings (the \"tactile\" object of a\n"
                     "config file, docs/signals.md); None for the defaults. tactile_rate_hz:\n"
                     "the sensor rate, unless the config has it. layout_mm: [5, 2] taxel\n"
                     "positions (x, y) in mm, or None for the config's or the default layout.\n"
                     "Raises ValueError for an unknown key or a bad value, with the config\n"
                     "parser's message.")
      .def(py::init<const py::object&, double, const py::object&>(), py::arg("config") = py::none(),
           py::arg("tactile_rate_hz") = 0.0, py::arg("layout_mm") = py::none())
      .def("push", &Stream::push, py::arg("samples"),
           "Appends samples [n, 2, 5] (field magnitude, uT), oldest first; n may be 0.")
      .def("outputs", &Stream::outputs, "The outputs after everything pushed so far.")
      .def("step", &Stream::step, py::arg("samples"), "push(samples), then outputs().")
      .def("reset", &Stream::reset, "Forgets all history (a new episode).")
      .def_property_readonly("samples_seen", &Stream::samples_seen)
      .def_property_readonly("frames_completed", &Stream::frames_completed)
      .def_property_readonly("config", &Stream::config,
                             "The resolved settings, as a dict (with the rate).");
}

}  // namespace craft::python
