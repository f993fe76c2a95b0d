# Evaluation (docs/method.md §11): the material-map metrics (iif_eval) and the extended render
# evaluation (iif_render_metrics: emission / re-render / CRF metrics, emitter accuracy), and the
# eval.* nodes.
add_library(iif_eval STATIC material_metrics.cpp materials_eval.cpp)
target_include_directories(iif_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(iif_eval PUBLIC iif_core PRIVATE iif_warnings)
target_link_libraries(iif_nodes PUBLIC iif_eval)

add_library(iif_render_metrics STATIC render_metrics.cpp emitter_accuracy.cpp emitters_json.cpp)
target_include_directories(iif_render_metrics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(iif_render_metrics PUBLIC iif_eval iif_render iif_scene iif_core PRIVATE iif_warnings)
target_link_libraries(iif_nodes PUBLIC iif_render_metrics)

# Node recipes (eval.materials, eval.render_metrics, eval.emitters, eval.emitters_file).
iif_add_nodes(
  ${CMAKE_CURRENT_SOURCE_DIR}/materials_eval_node.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/render_metrics_node.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/emitters_eval_node.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/emitters_file_node.cpp)

if(IIF_BUILD_TESTS)
  iif_add_test(eval_material_metrics_test SOURCES material_metrics_test.cpp LIBS iif_eval iif_core)
  iif_add_test(render_metrics_test SOURCES render_metrics_test.cpp LIBS iif_render_metrics)
  iif_add_test(emitter_accuracy_test SOURCES emitter_accuracy_test.cpp LIBS iif_render_metrics)
  iif_add_test(emitters_eval_node_test SOURCES emitters_eval_node_test.cpp LIBS iif::nodes_whole)
endif()
