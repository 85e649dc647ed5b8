// Python bindings of the native core (vitrify._native): C++ names in snake_case,
// geometry as NumPy arrays (convert.h). One binding file per stage (bind_*.cpp);
// this file makes the module, its error types and the progress callback's
// cancellation. Long calls release the GIL; progress callbacks re-acquire it
// (pybind11's std::function wrapper does).
#include <pybind11/pybind11.h>

#include <exception>

#include "bindings.h"
#include "vitrify/bond.h"
#include "vitrify/packing.h"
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
  // UnreachableFraction carries the best fraction found as `best`. The class is a
  // deliberately leaked reference: a static py::object would be released after the
  // interpreter is gone (at exit, or when Blender reloads the add-on).
  static PyObject* unreachable = PyErr_NewException("vitrify._native.UnreachableFraction", PyExc_ValueError, nullptr);
  m.attr("UnreachableFraction") = py::handle(unreachable);
  static PyObject* unreachable_bond = PyErr_NewException("vitrify._native.UnreachableBond", PyExc_ValueError, nullptr);
  m.attr("UnreachableBond") = py::handle(unreachable_bond);
  py::register_exception<MeshingError>(m, "MeshingError", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const UnreachableFraction& e) {
      py::object err = py::handle(unreachable)(e.what());
      err.attr("best") = e.best;
      PyErr_SetObject(unreachable, err.ptr());
    } catch (const UnreachableBond& e) {
      py::object err = py::handle(unreachable_bond)(e.what());
      err.attr("best") = e.best;
      PyErr_SetObject(unreachable_bond, err.ptr());
    }
  });

  binding::bind_geometry(m);
  binding::bind_grains(m);
  binding::bind_packing(m);
  binding::bind_element(m);
  binding::bind_mesh(m);
  binding::bind_bond(m);
}
