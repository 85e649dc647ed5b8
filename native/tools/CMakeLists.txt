# The TetGen worker process (vitrify/tetmesh.h explains why meshing runs out of
# process). It lands beside the Python module, where the pipeline looks for it. It
# shares only the exchange format (src/mesh/tetgen_io.h) with the core, not its code.
add_executable(vitrify_tetgen_worker tetgen_worker.cpp)
target_include_directories(vitrify_tetgen_worker SYSTEM PRIVATE ${TETGEN_INCLUDE_DIR})
target_include_directories(vitrify_tetgen_worker PRIVATE ${VITRIFY_PUBLIC_INCLUDE_DIR} ${VITRIFY_PRIVATE_INCLUDE_DIR})
target_compile_definitions(vitrify_tetgen_worker PRIVATE TETLIBRARY)
target_link_libraries(vitrify_tetgen_worker PRIVATE ${TETGEN_LIBRARY} vitrify_warnings)
set_target_properties(vitrify_tetgen_worker PROPERTIES
  OUTPUT_NAME vitrify-tetgen
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_SOURCE_DIR}/addon/vitrify)
