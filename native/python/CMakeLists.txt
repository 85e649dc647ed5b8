find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)
# NO_EXTRAS: no link-time optimisation (it only slows the link; the core is a static
# library compiled with -O3 already).
pybind11_add_module(_native MODULE NO_EXTRAS
  module.cpp
  convert.cpp
  bind_geometry.cpp
  bind_grains.cpp
  bind_packing.cpp
  bind_element.cpp
  bind_mesh.cpp
  bind_bond.cpp
)
target_link_libraries(_native PRIVATE vitrify_core vitrify_warnings)
# The one private header it needs: mesh/worker_process.h, for tetrahedralize_plc
# (a raw PLC through the worker process, for tests and tools).
target_include_directories(_native PRIVATE ${VITRIFY_PRIVATE_INCLUDE_DIR})
# The module lands inside the pure-Python package so that `addon/` is importable
# (and installable into Blender) straight from the source tree.
set_target_properties(_native PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_SOURCE_DIR}/addon/vitrify)
