# The core library, one folder per pipeline stage on the geometry layer:
#   geometry/ -> grains/ -> packing/ -> element/ -> mesh/ -> bond/
# Private headers are included by their folder ("mesh/plc.h"), public ones as
# "vitrify/...".

# CGAL's compile flags (-frounding-math) stay on the one source that needs them; its
# templates trip GCC 12's null-dereference analysis (third-party code).
add_library(vitrify_face_triangulation OBJECT mesh/face_triangulation.cpp)
target_include_directories(vitrify_face_triangulation PRIVATE ${VITRIFY_PRIVATE_INCLUDE_DIR})
target_link_libraries(vitrify_face_triangulation PRIVATE vitrify_warnings CGAL::CGAL)
set_source_files_properties(mesh/face_triangulation.cpp PROPERTIES COMPILE_OPTIONS "-Wno-null-dereference")

add_library(vitrify_core STATIC
  geometry/vec.cpp
  geometry/trimesh.cpp
  geometry/shape_measures.cpp
  geometry/mesh_validity.cpp
  geometry/mesh_repair.cpp
  geometry/decimate.cpp
  geometry/predicates.cpp
  geometry/distance.cpp
  geometry/hull.cpp
  geometry/clip.cpp
  geometry/convex_polytope.cpp
  geometry/bounding_sphere.cpp
  geometry/collision.cpp
  geometry/mesh_collision.cpp
  grains/grains.cpp
  packing/lattice.cpp
  packing/arrangement.cpp
  packing/monte_carlo.cpp
  packing/packing.cpp
  element/element.cpp
  mesh/box_face.cpp
  mesh/plc.cpp
  mesh/periodic_plc.cpp
  mesh/worker_process.cpp
  mesh/regions.cpp
  mesh/tetmesh.cpp
  $<TARGET_OBJECTS:vitrify_face_triangulation>
  bond/grain_scene.cpp
  bond/bridges.cpp
  bond/bond.cpp
  bond/solid.cpp
  util.cpp
)
target_include_directories(vitrify_core PUBLIC ${VITRIFY_PUBLIC_INCLUDE_DIR} PRIVATE ${VITRIFY_PRIVATE_INCLUDE_DIR})
# OpenMesh's templates, instantiated in decimate.cpp, trip GCC 12's
# maybe-uninitialized inside std::allocator (a false positive in third-party code).
set_source_files_properties(geometry/decimate.cpp PROPERTIES COMPILE_OPTIONS "-Wno-maybe-uninitialized")
target_link_libraries(vitrify_core PRIVATE vitrify_warnings Qhull::qhull_r embree OpenMeshTools OpenMeshCore $<LINK_ONLY:CGAL::CGAL>
                      PUBLIC Threads::Threads)
target_compile_definitions(vitrify_core PUBLIC VITRIFY_VERSION="${PROJECT_VERSION}")
