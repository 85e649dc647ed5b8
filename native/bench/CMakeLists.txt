find_package(benchmark CONFIG REQUIRED)
add_executable(vitrify_bench bench_core.cpp bench_collision.cpp)
# The benchmarks time private parts of the core too (GJK, the Embree scene), on the
# tests' meshes (tests/mesh_shapes.h).
target_include_directories(vitrify_bench PRIVATE ${VITRIFY_PRIVATE_INCLUDE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/../tests)
target_link_libraries(vitrify_bench PRIVATE vitrify_core vitrify_warnings benchmark::benchmark_main)
