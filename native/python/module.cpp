// Python bindings of the native core (vitrify._native): C++ names in snake_case,
// geometry as NumPy arrays (convert.h). One binding file per stage (bind_*.cpp);
// this file makes the module, its error types and the progress callback's
// cancellation. Long calls release the GIL; progress callbacks re-acquire it
// (pybind11's std::function wrapper does).
#include <pybind11/pybind11.h>

#include <exception>

#include "bindings.h"
#include "vitrify/errors.h"
#include "vitrify/progress.h"
#include "vitrify/tetmesh.h"

namespace py = pybind11;
using namespace vitrify;

PYBIND11_MODULE(_native, m) {
  m.doc() =
      "Vitrify native core: the pipeline's stages (grains, packing, element box cut, tetrahedral mesh, bond) "
      "and the geometry they share";
  m.attr("__version__") = VITRIFY_VERSION;

  // Cancelled: a progress callback returned False (vitrify/progress.h).
  py::register_exception<Cancelled>(m, "Cancelled", PyExc_RuntimeError);
  // UnreachableTarget (vitrify/errors.h: a grain or bond volume fraction that cannot
  // be met) carries the closest value found as `best`. The class is a deliberately
  // leaked reference: a static py::object would be released after the interpreter
  // is gone (at exit, or when Blender reloads the add-on).
  static PyObject* unreachable = PyErr_NewException("vitrify._native.UnreachableTarget", PyExc_ValueError, nullptr);
  m.attr("UnreachableTarget") = py::handle(unreachable);
  py::register_exception<MeshingError>(m, "MeshingError", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const UnreachableTarget& e) {
      py::object err = py::handle(unreachable)(e.what());
      err.attr("best") = e.best;
      PyErr_SetObject(unreachable, err.ptr());
    }
  });

  binding::bind_geometry(m);
  binding::bind_grains(m);
  binding::bind_packing(m);
  binding::bind_element(m);
  binding::bind_mesh(m);
  binding::bind_bond(m);
}
