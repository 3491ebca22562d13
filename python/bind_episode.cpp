// craft.read_episode / write_episode / validate_episode: the episode files of datasets/episode.h,
// as dicts of numpy arrays (craft/__init__.py wraps them in craft.Episode).

#include <pybind11/stl.h>

#include <string>
#include <type_traits>
#include <utility>

#include "arrays.h"
#include "bindings.h"
#include "datasets/episode.h"

namespace craft::python {

namespace {

/// One problem of a file, as craft.EpisodeError.problems and validate_episode() list it.
struct Problem {
  std::string file;
  EpisodeProblem problem;
  std::string text() const { return format_problem(file, problem); }
};

py::list problem_list(const std::string& file, const std::vector<EpisodeProblem>& problems) {
  py::list out;
  for (const auto& p : problems) out.append(Problem{file, p});
  return out;
}

template <class T>
py::object array_or_none(NdArray<T>&& a) {
  return a.empty() ? py::none() : py::object(to_numpy(std::move(a)));
}

template <class T>
py::object vector_or_none(std::vector<T>&& v) {
  return v.empty() ? py::none() : py::object(to_numpy(std::move(v)));
}

py::dict episode_dict(Episode&& ep) {
  py::dict d;
  d["qpos"] = array_or_none(std::move(ep.qpos));
  d["qvel"] = array_or_none(std::move(ep.qvel));
  d["action"] = array_or_none(std::move(ep.action));
  d["tactile"] = array_or_none(std::move(ep.tactile));
  d["tactile_layout_mm"] = array_or_none(std::move(ep.tactile_layout_mm));
  for (const auto& [key, list] :
       {std::pair<const char*, std::vector<std::string>*>{"tactile_names", &ep.tactile_names},
        {"joint_names", &ep.joint_names},
        {"action_names", &ep.action_names}}) {
    d[key] = list->empty() ? py::object(py::none()) : py::object(py::cast(*list));
  }
  d["t"] = vector_or_none(std::move(ep.t));
  d["tactile_t"] = vector_or_none(std::move(ep.tactile_t));
  d["labels"] = vector_or_none(std::move(ep.labels));
  py::dict images;
  for (auto& [camera, frames] : ep.images) images[py::str(camera)] = to_numpy(std::move(frames));
  d["images"] = images;
  py::dict attrs;
  attrs["sim"] = ep.sim;
  attrs["craft_format"] = ep.craft_format;
  attrs["control_rate_hz"] = ep.control_rate_hz;
  attrs["tactile_rate_hz"] = ep.tactile_rate_hz;
  attrs["torque_condition"] = ep.torque_condition;
  attrs["task"] = ep.task;
  attrs["outcome"] = ep.outcome;
  d["attrs"] = attrs;
  return d;
}

py::dict read(const std::string& path, bool images, const std::vector<std::string>& cameras) {
  datasets::EpisodeReadOptions options;
  options.images = images;
  options.cameras = cameras;
  Episode ep;
  {
    py::gil_scoped_release release;
    ep = datasets::read_episode(path, options);
  }
  return episode_dict(std::move(ep));
}

/// fields[key] (None or absent: empty).
py::object field(const py::dict& fields, const char* key) {
  return fields.contains(key) ? py::object(fields[key]) : py::object(py::none());
}

NdArray<float> floats(const py::dict& fields, const char* key) {
  const py::object value = field(fields, key);
  return value.is_none() ? NdArray<float>{} : float_ndarray(value, key);
}

/// fields[key] ("tactile_names", "joint_names", "action_names"): None or a list of str, one
/// per `what` ("sensor", "joint", ...).
std::vector<std::string> names(const py::dict& fields, const char* key, const char* what) {
  const py::object value = field(fields, key);
  if (value.is_none()) return {};
  std::vector<std::string> out;
  if (!py::isinstance<py::list>(value) && !py::isinstance<py::tuple>(value)) {
    throw py::value_error(std::string(key) + ": expected a list of str (one per " + what +
                          "), found " + std::string(py::str(value.get_type().attr("__name__"))));
  }
  for (const py::handle item : value) {
    if (!py::isinstance<py::str>(item)) {
      throw py::value_error(std::string(key) + ": expected a list of str, found an item of type " +
                            std::string(py::str(item.get_type().attr("__name__"))));
    }
    out.push_back(item.cast<std::string>());
  }
  return out;
}

std::vector<double> times(const py::dict& fields, const char* key) {
  const py::object value = field(fields, key);
  if (value.is_none()) return {};
  const py::array a = py::array::ensure(value);
  const char kind = a ? a.dtype().kind() : '?';
  if (kind != 'f' && kind != 'i' && kind != 'u') {
    throw py::value_error(std::string(key) + ": expected an array of seconds, found " +
                          (a ? std::string(py::str(a.dtype())) : "a non-array"));
  }
  require_shape(a, {-1}, key, "[N] seconds");
  const auto d = py::array_t<double, py::array::forcecast>::ensure(a);
  return {d.data(), d.data() + d.size()};
}

std::vector<uint8_t> labels(const py::dict& fields) {
  const py::object value = field(fields, "labels");
  if (value.is_none()) return {};
  const py::array a = py::array::ensure(value);
  const char kind = a ? a.dtype().kind() : '?';
  if (kind != 'i' && kind != 'u') {
    throw py::value_error(
        "labels: expected an integer array (0 no-contact, 1 success, "
        "2 failure), found " +
        (a ? std::string(py::str(a.dtype())) : "a non-array"));
  }
  require_shape(a, {-1}, "labels", "[T]");
  // Unsigned labels as unsigned: a uint64 past int64's range must not wrap to a small number.
  const auto wide = py::array_t<double, py::array::forcecast>::ensure(a);
  std::vector<uint8_t> out(static_cast<size_t>(wide.size()));
  for (py::ssize_t i = 0; i < wide.size(); ++i) {
    const double v = wide.data()[i];
    if (v < 0 || v > 255) {
      throw py::value_error("labels: expected values 0..2, found " +
                            std::string(py::str(a[py::int_(i)])) + " at " + std::to_string(i));
    }
    out[static_cast<size_t>(i)] = static_cast<uint8_t>(v);
  }
  return out;
}

/// attrs[key] as T; ValueError naming the key and the type expected.
template <class T>
T attr_as(py::handle value, const std::string& key, const char* expected) {
  const bool is_bool = PyBool_Check(value.ptr());
  const bool ok = std::is_same_v<T, bool>          ? is_bool
                  : std::is_same_v<T, std::string> ? PyUnicode_Check(value.ptr())
                  : std::is_same_v<T, int>         ? PyIndex_Check(value.ptr()) && !is_bool
                                                   : PyNumber_Check(value.ptr()) && !is_bool;
  const auto refuse = [&] {
    return py::value_error("attrs: " + key + ": expected " + expected + ", found " +
                           std::string(py::repr(value)));
  };
  if (!ok) throw refuse();
  try {
    return value.cast<T>();
  } catch (const py::cast_error&) {
    throw refuse();
  }
}

void read_attrs(const py::dict& attrs, Episode& ep) {
  for (const auto& item : attrs) {
    const std::string key = py::str(item.first);
    const py::handle value = item.second;
    if (key == "sim") {
      ep.sim = attr_as<bool>(value, key, "True or False");
    } else if (key == "craft_format") {
      ep.craft_format = attr_as<int>(value, key, "an integer");
    } else if (key == "control_rate_hz") {
      ep.control_rate_hz = attr_as<double>(value, key, "a rate in Hz");
    } else if (key == "tactile_rate_hz") {
      ep.tactile_rate_hz = attr_as<double>(value, key, "a rate in Hz");
    } else if (key == "torque_condition") {
      ep.torque_condition = attr_as<std::string>(value, key, "a string");
    } else if (key == "task") {
      ep.task = attr_as<std::string>(value, key, "a string");
    } else if (key == "outcome") {
      ep.outcome = attr_as<std::string>(value, key, "\"success\", \"failure\" or \"\"");
    } else {
      throw py::value_error("attrs: unknown key '" + key +
                            "'; expected sim, craft_format, control_rate_hz, tactile_rate_hz, "
                            "torque_condition, task or outcome");
    }
  }
}

Episode episode_from(const py::dict& fields) {
  Episode ep;
  ep.qpos = floats(fields, "qpos");
  ep.qvel = floats(fields, "qvel");
  ep.action = floats(fields, "action");
  ep.tactile = floats(fields, "tactile");
  ep.tactile_layout_mm = floats(fields, "tactile_layout_mm");
  ep.tactile_names = names(fields, "tactile_names", "sensor");
  ep.joint_names = names(fields, "joint_names", "joint of qpos");
  ep.action_names = names(fields, "action_names", "action entry");
  ep.t = times(fields, "t");
  ep.tactile_t = times(fields, "tactile_t");
  ep.labels = labels(fields);
  const py::object images = field(fields, "images");
  if (!images.is_none()) {
    for (const auto& item : images.cast<py::dict>()) {
      const std::string camera = py::str(item.first);
      const auto frames = uint8_array(item.second, "images['" + camera + "']");
      NdArray<uint8_t> a(std::vector<int64_t>(frames.shape(), frames.shape() + frames.ndim()));
      std::copy(frames.data(), frames.data() + frames.size(), a.data.begin());
      ep.images[camera] = std::move(a);
    }
  }
  const py::object attrs = field(fields, "attrs");
  if (!attrs.is_none()) read_attrs(attrs.cast<py::dict>(), ep);
  return ep;
}

void write(const std::string& path, const py::dict& fields, int image_gzip_level) {
  if (image_gzip_level < 0 || image_gzip_level > 9) {
    throw py::value_error("image_gzip_level: expected 0 (none) to 9, found " +
                          std::to_string(image_gzip_level));
  }
  const Episode ep = episode_from(fields);
  datasets::EpisodeWriteOptions options;
  options.image_gzip_level = image_gzip_level;
  py::gil_scoped_release release;
  datasets::write_episode(path, ep, options);
}

py::list validate_file(const std::string& path) {
  datasets::EpisodeSummary summary;
  {
    py::gil_scoped_release release;
    summary = datasets::inspect_episode(path);
  }
  return problem_list(path, summary.problems);
}

py::list validate_fields(const py::dict& fields) {
  return problem_list("<episode>", validate_episode(episode_from(fields)));
}

/// tactile_step_ends() of a valid episode: step t owns samples [ends[t-1], ends[t]).
py::array step_ends(const py::dict& fields) {
  const Episode ep = episode_from(fields);
  const auto problems = validate_episode(ep);
  if (!problems.empty()) throw EpisodeError("<episode>", problems);
  return to_numpy(tactile_step_ends(ep));
}

}  // namespace

py::list episode_problems(const EpisodeError& e) {
  return problem_list(e.file(), e.problems());
}

void bind_episode(py::module_& m) {
  py::class_<Problem>(m, "EpisodeProblem",
                      "One thing wrong with an episode: the object (a dataset path such as\n"
                      "'/action', or 'attribute tactile_rate_hz'), what was expected and what\n"
                      "was found.")
      .def_readonly("file", &Problem::file)
      .def_property_readonly("object", [](const Problem& p) { return p.problem.object; })
      .def_property_readonly("expected", [](const Problem& p) { return p.problem.expected; })
      .def_property_readonly("found", [](const Problem& p) { return p.problem.found; })
      .def("__str__", &Problem::text)
      .def("__repr__", [](const Problem& p) { return "<EpisodeProblem " + p.text() + ">"; });
  m.def("_read_episode", &read, py::arg("path"), py::arg("images") = true,
        py::arg("cameras") = std::vector<std::string>{});
  m.def("_write_episode", &write, py::arg("path"), py::arg("fields"),
        py::arg("image_gzip_level") = 1);
  m.def("_validate_episode_file", &validate_file, py::arg("path"));
  m.def("_validate_episode_fields", &validate_fields, py::arg("fields"));
  m.def("_tactile_step_ends", &step_ends, py::arg("fields"));
  m.attr("FORMAT_VERSION") = kCraftFormatVersion;
}

}  // namespace craft::python
