find_package(Qhull CONFIG REQUIRED)
find_package(Threads REQUIRED)
# TetGen (Debian's libtet1.5-dev: a header and a library, no CMake config), built
# with TETLIBRARY (errors throw int). Only the worker executable links it.
find_path(TETGEN_INCLUDE_DIR tetgen.h REQUIRED)
find_library(TETGEN_LIBRARY tet REQUIRED)
find_package(embree 3.13 CONFIG REQUIRED)
find_package(OpenMesh CONFIG REQUIRED)
# CGAL (Debian's libcgal-dev, header-only): the exact constrained Delaunay
# triangulation of the box faces, in face_triangulation.cpp only.
find_package(CGAL 5.5 CONFIG REQUIRED)

# CGAL's compile flags (-frounding-math) stay on the one source that needs them; its
# templates trip GCC 12's null-dereference analysis (third-party code).
add_library(vitrify_face_triangulation OBJECT src/face_triangulation.cpp)
target_link_libraries(vitrify_face_triangulation PRIVATE vitrify_warnings CGAL::CGAL)
set_source_files_properties(src/face_triangulation.cpp PROPERTIES COMPILE_OPTIONS "-Wno-null-dereference")

# The core library: one source per topic; stages (grains, packing, element) sit on
# the geometry layer (trimesh, hull, clip, bounding_sphere, collision, distance).
add_library(vitrify_core STATIC
  src/vec.cpp
  src/trimesh.cpp
  src/shape_measures.cpp
  src/mesh_validity.cpp
  src/mesh_repair.cpp
  src/decimate.cpp
  src/predicates.cpp
  src/distance.cpp
  src/hull.cpp
  src/clip.cpp
  src/bounding_sphere.cpp
  src/collision.cpp
  src/mesh_collision.cpp
  src/grains.cpp
  src/lattice.cpp
  src/arrangement.cpp
  src/packing.cpp
  src/element.cpp
  src/tetmesh.cpp
  $<TARGET_OBJECTS:vitrify_face_triangulation>
  src/grain_scene.cpp
  src/bridges.cpp
  src/bond.cpp
)
target_include_directories(vitrify_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# OpenMesh's templates, instantiated in decimate.cpp, trip GCC 12's
# maybe-uninitialized inside std::allocator (a false positive in third-party code).
set_source_files_properties(src/decimate.cpp PROPERTIES COMPILE_OPTIONS "-Wno-maybe-uninitialized")
target_link_libraries(vitrify_core PRIVATE vitrify_warnings Qhull::qhull_r embree OpenMeshTools OpenMeshCore $<LINK_ONLY:CGAL::CGAL>
                      PUBLIC Threads::Threads)
target_compile_definitions(vitrify_core PUBLIC VITRIFY_VERSION="${PROJECT_VERSION}")

# The TetGen worker process (tetmesh.h explains why meshing runs out of process).
# It lands beside the Python module, where the pipeline looks for it.
add_executable(vitrify_tetgen_worker tools/tetgen_worker.cpp)
target_include_directories(vitrify_tetgen_worker SYSTEM PRIVATE ${TETGEN_INCLUDE_DIR})
target_include_directories(vitrify_tetgen_worker PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(vitrify_tetgen_worker PRIVATE TETLIBRARY)
target_link_libraries(vitrify_tetgen_worker PRIVATE ${TETGEN_LIBRARY} vitrify_warnings)
set_target_properties(vitrify_tetgen_worker PROPERTIES
  OUTPUT_NAME vitrify-tetgen
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_SOURCE_DIR}/addon/vitrify)

if(VITRIFY_BUILD_PYTHON)
  find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG REQUIRED)
  # NO_EXTRAS: no link-time optimisation (it only slows the link; the core is a static
  # library compiled with -O3 already).
  pybind11_add_module(_native MODULE NO_EXTRAS python/module.cpp)
  target_link_libraries(_native PRIVATE vitrify_core vitrify_warnings)
  # The module lands inside the pure-Python package so that `addon/` is importable
  # (and installable into Blender) straight from the source tree.
  set_target_properties(_native PROPERTIES
    LIBRARY_OUTPUT_DIRECTORY ${PROJECT_SOURCE_DIR}/addon/vitrify)
endif()

if(VITRIFY_BUILD_TESTS)
  find_package(GTest CONFIG REQUIRED)
  add_executable(vitrify_tests
    tests/test_vec.cpp
    tests/test_trimesh.cpp
    tests/test_mesh_validity.cpp
    tests/test_mesh_repair.cpp
    tests/test_predicates.cpp
    tests/test_distance.cpp
    tests/test_hull.cpp
    tests/test_clip.cpp
    tests/test_bounding_sphere.cpp
    tests/test_collision.cpp
    tests/test_grains.cpp
    tests/test_packing.cpp
    tests/test_element.cpp
    tests/test_tetmesh.cpp
    tests/test_grain_scene.cpp
    tests/test_bond.cpp
    tests/test_nonconvex.cpp
  )
  target_link_libraries(vitrify_tests PRIVATE vitrify_core vitrify_warnings GTest::gtest_main)
  target_compile_definitions(vitrify_tests PRIVATE VITRIFY_TETGEN_WORKER="$<TARGET_FILE:vitrify_tetgen_worker>")
  add_dependencies(vitrify_tests vitrify_tetgen_worker)
  include(GoogleTest)
  gtest_discover_tests(vitrify_tests DISCOVERY_TIMEOUT 60)
endif()

if(VITRIFY_BUILD_BENCHMARKS)
  find_package(benchmark CONFIG REQUIRED)
  add_executable(vitrify_bench bench/bench_core.cpp bench/bench_collision.cpp)
  target_link_libraries(vitrify_bench PRIVATE vitrify_core vitrify_warnings benchmark::benchmark_main)
endif()
