// craft._craft: the extension behind the Python package craft (python/craft/__init__.py).

#include <pybind11/pybind11.h>

#include "bindings.h"
#include "core/error.h"

namespace craft::python {

namespace {

Exceptions* g_exceptions = nullptr;

py::object new_exception(py::module_& m, const char* name, py::handle bases, const char* doc) {
  py::object type =
      py::reinterpret_steal<py::object>(PyErr_NewExceptionWithDoc(name, doc, bases.ptr(), nullptr));
  if (!type) throw py::error_already_set();
  m.attr(std::string(name).substr(std::string(name).rfind('.') + 1).c_str()) = type;
  return type;
}

/// The library's exceptions as Python's: an invalid episode file as craft.EpisodeError with its
/// problems, a usage error as ValueError, anything else as craft.Error.
void translate(std::exception_ptr p) {
  try {
    if (p) std::rethrow_exception(p);
  } catch (const EpisodeError& e) {
    py::object error = g_exceptions->episode_error(e.what());
    error.attr("file") = e.file();
    error.attr("problems") = episode_problems(e);
    PyErr_SetObject(g_exceptions->episode_error.ptr(), error.ptr());
  } catch (const NotImplementedError& e) {
    PyErr_SetString(PyExc_NotImplementedError, e.what());
  } catch (const UsageError& e) {
    PyErr_SetString(PyExc_ValueError, e.what());
  } catch (const Error& e) {
    PyErr_SetString(g_exceptions->error.ptr(), e.what());
  }
}

}  // namespace

const Exceptions& exceptions() {
  return *g_exceptions;
}

}  // namespace craft::python

PYBIND11_MODULE(_craft, m) {
  namespace py = pybind11;
  using namespace craft::python;
  m.doc() = "The extension behind the craft package; import craft instead.";
  m.attr("__version__") = CRAFT_VERSION;
  // Made once and kept for the life of the process, as the module's own types are.
  g_exceptions = new Exceptions();
  g_exceptions->error = new_exception(m, "craft.Error", PyExc_Exception,
                                      "A CRAFT operation failed; the message names the file, "
                                      "the field, what was expected and what was found.");
  g_exceptions->episode_error = new_exception(
      m, "craft.EpisodeError", py::make_tuple(g_exceptions->error, py::handle(PyExc_ValueError)),
      "An invalid episode file: .file, and .problems lists every EpisodeProblem.");
  g_exceptions->bundle_error = new_exception(
      m, "craft.BundleError", g_exceptions->error,
      "A bundle the runtime refuses: .code is 'not_found', 'corrupt' or 'not_implemented'.");
  py::register_exception_translator(&translate);
  bind_signals(m);
  bind_episode(m);
  bind_tactile(m);
  bind_runtime(m);
  bind_recorder(m);
  // The types print as craft.X, where users import them from.
  for (const char* name : {"EpisodeProblem", "TactileStream", "TactileOutputs", "Runtime",
                           "RuntimeInfo", "CameraSpec", "StepResult"}) {
    m.attr(name).attr("__module__") = "craft";
  }
}
