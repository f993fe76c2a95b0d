# Export: JSON, EXR maps, glTF 2.0 (its texture atlas and bake are fusion/triangle_atlas.h and
# fusion/atlas_bake.h).
find_package(TinyGLTF REQUIRED GLOBAL)  # GLOBAL: tests/integration links it too. Debian: libtinygltf-dev (shared library build of tinygltf)
iif_find_openimageio()

add_library(iif_export STATIC
  gltf_writer.cpp
  emission_map.cpp
  export_json.cpp
  pareto_plot.cpp)
target_include_directories(iif_export PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(iif_export PUBLIC iif_fusion iif_scene iif_core TBB::tbb PRIVATE TinyGLTF::TinyGLTF OpenImageIO::OpenImageIO iif_warnings)
if(TARGET iif_render)
  target_link_libraries(iif_export PUBLIC iif_render)
endif()
target_link_libraries(iif_nodes PUBLIC iif_export)

if(IIF_BUILD_TESTS)
  iif_add_test(gltf_writer_test SOURCES gltf_writer_test.cpp LIBS iif_export TinyGLTF::TinyGLTF)
  iif_add_test(export_json_test SOURCES export_json_test.cpp LIBS iif_export)
  iif_add_test(pareto_plot_test SOURCES pareto_plot_test.cpp LIBS iif_export)
  iif_add_test(export_emission_map_test SOURCES emission_map_test.cpp LIBS iif_export)
endif()

# Node recipes (export.*).
iif_add_nodes(
  ${CMAKE_CURRENT_SOURCE_DIR}/export_json_node.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/export_gltf_node.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/export_maps_node.cpp)
