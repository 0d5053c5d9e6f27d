// The compiled part of the Python package hopnav (hopnav._hopnav): exceptions here, the rest in
// bind_geometry.cpp (meshes, gravity, bodies, feature maps) and bind_simulation.cpp (hops,
// scenarios, policies, episodes, sampling, training, evaluation).
#include <pybind11/pybind11.h>

#include "bindings.hpp"
#include "hopnav/core/error.hpp"

namespace py = pybind11;

PYBIND11_MODULE(_hopnav, m) {
  m.doc() = "hopnav: planning for hopping rovers on small bodies (SI units, body-fixed frame throughout)";
  m.attr("__version__") = HOPNAV_VERSION_STRING;
  // One Python class per C++ error class, with the library's one-line message ("<source>: <problem>").
  // Translators run newest first, so the base is registered before its subclasses.
  static py::exception<hopnav::Error> error(m, "Error", PyExc_RuntimeError);
  static py::exception<hopnav::InputError> input_error(m, "InputError", error.ptr());
  static py::exception<hopnav::InternalError> internal_error(m, "InternalError", error.ptr());
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const hopnav::InputError& e) {
      PyErr_SetString(input_error.ptr(), e.what());
    } catch (const hopnav::InternalError& e) {
      PyErr_SetString(internal_error.ptr(), e.what());
    } catch (const hopnav::Error& e) {
      PyErr_SetString(error.ptr(), e.what());
    }
  });
  hopnav::python::bind_geometry(m);
  hopnav::python::bind_simulation(m);
}
