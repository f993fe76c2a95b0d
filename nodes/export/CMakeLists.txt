# Export (JSON, EXR maps, glTF 2.0) and the extended render evaluation (nodes/eval/render_*,
# emission / re-render / CRF metrics), which lives beside the fusion metrics in nodes/eval/ but
# is built from here.
find_package(TinyGLTF REQUIRED GLOBAL)  # GLOBAL: tests/integration links it too. Debian: libtinygltf-dev (shared library build of tinygltf)
iif_find_openimageio()

add_library(iif_render_metrics STATIC ../eval/render_metrics.cpp ../eval/emitter_accuracy.cpp ../eval/emitters_json.cpp)
target_include_directories(iif_render_metrics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(iif_render_metrics PUBLIC iif_eval iif_scene iif_core PRIVATE iif_warnings)

add_library(iif_export STATIC
  triangle_atlas.cpp
  atlas_bake.cpp
  gltf_writer.cpp
  emission_map.cpp
  export_json.cpp
  pareto_plot.cpp)
target_include_directories(iif_export PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(iif_export PUBLIC iif_fusion iif_scene iif_core TBB::tbb PRIVATE TinyGLTF::TinyGLTF OpenImageIO::OpenImageIO iif_warnings)
if(TARGET iif_render)
  target_link_libraries(iif_export PUBLIC iif_render)
endif()
target_link_libraries(iif_nodes PUBLIC iif_export iif_render_metrics)

if(IIF_BUILD_TESTS)
  iif_add_test(render_metrics_test SOURCES ../eval/render_metrics_test.cpp LIBS iif_render_metrics)
  iif_add_test(emitter_accuracy_test SOURCES ../eval/emitter_accuracy_test.cpp LIBS iif_render_metrics)
  iif_add_test(emitters_eval_node_test SOURCES ../eval/emitters_eval_node_test.cpp LIBS iif::nodes_whole)
  iif_add_test(triangle_atlas_test SOURCES triangle_atlas_test.cpp LIBS iif_export)
  iif_add_test(gltf_writer_test SOURCES gltf_writer_test.cpp LIBS iif_export TinyGLTF::TinyGLTF)
  iif_add_test(export_json_test SOURCES export_json_test.cpp LIBS iif_export)
  iif_add_test(pareto_plot_test SOURCES pareto_plot_test.cpp LIBS iif_export)
endif()

# Node recipes (export.*, eval.render_metrics, eval.emitters, eval.emitters_file).
iif_add_nodes(
  ${CMAKE_CURRENT_SOURCE_DIR}/export_json_node.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/export_gltf_node.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/export_maps_node.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/../eval/render_metrics_node.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/../eval/emitters_eval_node.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/../eval/emitters_file_node.cpp)
