// The binding of each stage (bind_*.cpp), called in pipeline order by module.cpp.
// The opaque vectors are declared here so that every binding file sees the same
// (a list type per element, not a copy to a Python list).
#pragma once

#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl_bind.h>

#include <vector>

#include "vitrify/bridges.h"
#include "vitrify/element.h"
#include "vitrify/grains.h"

PYBIND11_MAKE_OPAQUE(std::vector<vitrify::Grain>)
PYBIND11_MAKE_OPAQUE(std::vector<vitrify::ElementGrain>)
PYBIND11_MAKE_OPAQUE(std::vector<vitrify::Bridge>)

namespace vitrify::binding {

void bind_geometry(pybind11::module_& m);
void bind_grains(pybind11::module_& m);
void bind_packing(pybind11::module_& m);
void bind_element(pybind11::module_& m);
void bind_mesh(pybind11::module_& m);
void bind_bond(pybind11::module_& m);

}  // namespace vitrify::binding
