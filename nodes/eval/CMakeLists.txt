# Evaluation of material maps (docs/method.md §11): metrics library + the eval.materials node.
# (render_metrics.* in this folder are built from nodes/export/CMakeLists.txt.)
add_library(iif_eval STATIC material_metrics.cpp materials_eval.cpp)
target_include_directories(iif_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(iif_eval PUBLIC iif_core PRIVATE iif_warnings)
target_link_libraries(iif_nodes PUBLIC iif_eval)
iif_add_nodes(materials_eval_node.cpp)

if(IIF_BUILD_TESTS)
  iif_add_test(eval_material_metrics_test SOURCES material_metrics_test.cpp LIBS iif_eval iif_core)
endif()
