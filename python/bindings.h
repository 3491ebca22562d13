#pragma once
// The parts of craft._craft, one source file each (module.cpp puts them together).

#include <pybind11/pybind11.h>

#include "core/config.h"
#include "domain/episode.h"

namespace craft::python {

namespace py = pybind11;

/// The package's exception types, made once by module.cpp.
struct Exceptions {
  py::object error;          ///< craft.Error (Exception): a failed operation
  py::object episode_error;  ///< craft.EpisodeError (craft.Error): an invalid episode file
  py::object bundle_error;   ///< craft.BundleError (craft.Error): a bundle the runtime refuses
};
const Exceptions& exceptions();

/// craft.EpisodeError.problems of `e` (bind_episode.cpp).
py::list episode_problems(const EpisodeError& e);

/// A dict (or None) as the JSON the library's config parsers read.
Json json_of(py::handle value, const std::string& name);

void bind_signals(py::module_& m);
void bind_episode(py::module_& m);
void bind_tactile(py::module_& m);
void bind_runtime(py::module_& m);
void bind_recorder(py::module_& m);

}  // namespace craft::python
