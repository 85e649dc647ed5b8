# The native tree: one directory per target, packages found once here.
#   src/    vitrify_core, the C++ core (one folder per pipeline stage)
#   tools/  vitrify-tetgen, the TetGen worker process
#   python/ _native, the pybind11 module
#   tests/  vitrify_tests (GoogleTest)
#   bench/  vitrify_bench (Google Benchmark)
find_package(Qhull CONFIG REQUIRED)
find_package(Threads REQUIRED)
# TetGen (Debian's libtet1.5-dev: a header and a library, no CMake config), built
# with TETLIBRARY (errors throw int). Only the worker executable links it.
find_path(TETGEN_INCLUDE_DIR tetgen.h REQUIRED)
find_library(TETGEN_LIBRARY tet REQUIRED)
find_package(embree 3.13 CONFIG REQUIRED)
find_package(OpenMesh CONFIG REQUIRED)
# CGAL (Debian's libcgal-dev, header-only): the exact constrained Delaunay
# triangulation of the box faces, in src/mesh/face_triangulation.cpp only.
find_package(CGAL 5.5 CONFIG REQUIRED)

# Public headers (the stages and what they exchange) and the private ones, which
# only the core, the worker and the tests see.
set(VITRIFY_PUBLIC_INCLUDE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/include)
set(VITRIFY_PRIVATE_INCLUDE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/src)

add_subdirectory(src)
add_subdirectory(tools)
if(VITRIFY_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(VITRIFY_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(VITRIFY_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
