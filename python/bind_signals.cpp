// craft.signals: the transforms of `craft signal` (src/signals) on numpy arrays.

#include <pybind11/stl.h>

#include <array>
#include <utility>

#include "arrays.h"
#include "bindings.h"
#include "core/error.h"
#include "signals/butterworth.h"
#include "signals/cwt.h"
#include "signals/kde.h"

namespace craft::python {

namespace {

/// Runs `f`, turning the library's refusals (craft::Error) into ValueError with its message,
/// which starts with `what` (the function's name).
template <class F>
py::array refusing(const std::string& what, F&& f) {
  try {
    return std::forward<F>(f)();
  } catch (const Error& e) {
    const std::string message = e.what();
    throw py::value_error(message.rfind(what, 0) == 0 ? message : what + ": " + message);
  }
}

/// A signal [N] or [B, N], finite, as the library takes it.
NdArray<float> signal_rows(py::handle x, const char* what) {
  NdArray<float> a = float_ndarray(x, std::string(what) + ": x");
  if (a.rank() != 1 && a.rank() != 2) {
    throw py::value_error(std::string(what) + ": x: expected [N] or [B, N], found " +
                          shape_string(a.shape));
  }
  require_finite(a.data.data(), a.size(), std::string(what) + ": x");
  return a;
}

py::array cwt(const py::object& x, double fs_hz, double fmin_hz, double fmax_hz, int num_scales,
              double omega0) {
  return refusing("craft.signals.cwt", [&] {
    const signals::CwtSpec spec{fs_hz, fmin_hz, fmax_hz, num_scales, omega0};
    spec.validate("craft.signals.cwt");
    const NdArray<float> signal = signal_rows(x, "craft.signals.cwt");
    NdArray<float> out;
    {
      py::gil_scoped_release release;
      out = signals::cwt_magnitude(signal, spec);
    }
    return to_numpy(std::move(out));
  });
}

py::array cwt_frequencies(double fs_hz, double fmin_hz, double fmax_hz, int num_scales,
                          double omega0) {
  return refusing("craft.signals.cwt_frequencies", [&] {
    const signals::CwtSpec spec{fs_hz, fmin_hz, fmax_hz, num_scales, omega0};
    spec.validate("craft.signals.cwt_frequencies");
    return to_numpy(signals::cwt_frequencies_hz(spec));
  });
}

py::array bandpass(const py::object& x, double fs_hz, double low_hz, double high_hz, int order,
                   const std::string& mode) {
  return refusing("craft.signals.bandpass", [&] {
    const signals::FilterMode filter =
        signals::parse_filter_mode(mode, "craft.signals.bandpass: mode");
    const signals::Sos sos =
        signals::butter_bandpass(order, low_hz, high_hz, fs_hz, "craft.signals.bandpass");
    const NdArray<float> signal = signal_rows(x, "craft.signals.bandpass");
    NdArray<float> out;
    {
      py::gil_scoped_release release;
      out = signals::bandpass(signal, sos, filter);
    }
    return to_numpy(std::move(out));
  });
}

py::array kde(const py::object& positions_mm, const py::object& values,
              std::pair<int64_t, int64_t> grid, std::array<double, 4> extent, double sigma_mm) {
  return refusing("craft.signals.kde", [&] {
    const signals::KdeGrid spec{grid.first, grid.second, extent[0], extent[1],
                                extent[2],  extent[3],   sigma_mm};
    spec.validate("craft.signals.kde");
    const NdArray<float> p = float_ndarray(positions_mm, "craft.signals.kde: positions_mm");
    if (p.rank() != 2 || p.dim(1) != 2) {
      throw py::value_error("craft.signals.kde: positions_mm: expected [M, 2] (x, y), found " +
                            shape_string(p.shape));
    }
    const NdArray<float> v = float_ndarray(values, "craft.signals.kde: values");
    if ((v.rank() != 1 && v.rank() != 2) || v.shape.back() != p.dim(0)) {
      const std::string m = std::to_string(p.dim(0));
      throw py::value_error("craft.signals.kde: values: expected [" + m + "] or [B, " + m +
                            "] (M from positions_mm), found " + shape_string(v.shape));
    }
    require_finite(p.data.data(), p.size(), "craft.signals.kde: positions_mm");
    require_finite(v.data.data(), v.size(), "craft.signals.kde: values");
    NdArray<float> out;
    {
      py::gil_scoped_release release;
      out = signals::kde_images(p, v, spec);
    }
    return to_numpy(std::move(out));
  });
}

}  // namespace

void bind_signals(py::module_& m) {
  py::module_ s = m.def_submodule(
      "signals",
      "The mechanoreceptor transforms of `craft signal` on numpy arrays (docs/signals.md).\n\n"
      "Inputs are float32 or float64 arrays of any layout; outputs are float32 arrays of the\n"
      "shapes `craft signal` writes. Bad settings raise ValueError with the CLI's message.");
  s.def("cwt", &cwt, py::arg("x"), py::arg("fs_hz"), py::arg("fmin_hz"), py::arg("fmax_hz"),
        py::arg("num_scales"), py::arg("omega0") = 6.0,
        "Complex Morlet CWT magnitude |W|.\n\n"
        "x: [N] or [B, N] samples at fs_hz. Returns float32 [S, N] or [B, S, N]; row i is the\n"
        "frequency fmin_hz * (fmax_hz / fmin_hz) ** (i / (S - 1)), ascending (see\n"
        "cwt_frequencies). Raises ValueError for fs_hz <= 0, fmin_hz <= 0, fmin_hz >= fmax_hz,\n"
        "fmax_hz at or above Nyquist (fs_hz / 2), num_scales < 1, omega0 <= 0, or x of another\n"
        "rank or dtype.");
  s.def("cwt_frequencies", &cwt_frequencies, py::arg("fs_hz"), py::arg("fmin_hz"),
        py::arg("fmax_hz"), py::arg("num_scales"), py::arg("omega0") = 6.0,
        "The row frequencies of cwt() with the same settings: float64 [S], Hz, ascending.");
  s.def("bandpass", &bandpass, py::arg("x"), py::arg("fs_hz"), py::arg("low_hz"),
        py::arg("high_hz"), py::arg("order") = 4, py::arg("mode") = "causal",
        "Butterworth band-pass, as scipy.signal.butter(order, [low_hz, high_hz], 'bandpass',\n"
        "fs=fs_hz, output='sos').\n\n"
        "x: [N] or [B, N], each row filtered on its own. mode 'causal' is sosfilt from zero\n"
        "state; 'zerophase' is sosfiltfilt with odd padding. Returns float32 of x's shape.\n"
        "Raises ValueError for order < 1, low_hz <= 0, low_hz >= high_hz, high_hz at or above\n"
        "Nyquist, an unknown mode, or a zero-phase x not longer than the padding.");
  s.def("kde", &kde, py::arg("positions_mm"), py::arg("values"),
        py::arg("grid") = std::pair<int64_t, int64_t>{32, 32},
        py::arg("extent") = std::array<double, 4>{-10.0, 10.0, -10.0, 10.0},
        py::arg("sigma_mm") = 3.0,
        "SA pressure image: img(y, x) = sum_m v_m N((x, y); p_m, sigma_mm^2 I).\n\n"
        "positions_mm: [M, 2] (x, y) in mm. values: [M] or [B, M]. grid: (H, W). extent:\n"
        "(xmin, xmax, ymin, ymax) in mm, the pixel edges. Returns float32 [H, W] or [B, H, W],\n"
        "row 0 = ymin, in values' unit per mm^2. Raises ValueError for a grid below 1, an empty\n"
        "extent, sigma_mm <= 0, or mismatched shapes.");
}

}  // namespace craft::python
