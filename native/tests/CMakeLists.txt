find_package(GTest CONFIG REQUIRED)
add_executable(vitrify_tests
  test_vec.cpp
  test_trimesh.cpp
  test_mesh_validity.cpp
  test_mesh_repair.cpp
  test_predicates.cpp
  test_distance.cpp
  test_hull.cpp
  test_clip.cpp
  test_bounding_sphere.cpp
  test_collision.cpp
  test_grains.cpp
  test_packing.cpp
  test_element.cpp
  test_tetmesh.cpp
  test_grain_scene.cpp
  test_bond.cpp
  test_bond_solid.cpp
  test_nonconvex.cpp
)
# The tests reach the core's private headers too (GJK, predicates, the PLC, the
# Embree scene).
target_include_directories(vitrify_tests PRIVATE ${VITRIFY_PRIVATE_INCLUDE_DIR})
target_link_libraries(vitrify_tests PRIVATE vitrify_core vitrify_warnings GTest::gtest_main)
target_compile_definitions(vitrify_tests PRIVATE VITRIFY_TETGEN_WORKER="$<TARGET_FILE:vitrify_tetgen_worker>")
add_dependencies(vitrify_tests vitrify_tetgen_worker)
include(GoogleTest)
gtest_discover_tests(vitrify_tests DISCOVERY_TIMEOUT 60)
