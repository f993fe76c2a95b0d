# Relighting: emitter edits (switch, rescale, add area / point lights) and the path-traced
# render of the reconstructed scene with a baked MaterialField (fusion/baked_materials.h).
add_library(iif_relight STATIC emitter_edit.cpp relight_render.cpp)
target_include_directories(iif_relight PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(iif_relight PUBLIC iif_export iif_render_metrics iif_render iif_scene iif_core TBB::tbb nlohmann_json::nlohmann_json
                      PRIVATE iif_warnings)
target_link_libraries(iif_nodes PUBLIC iif_relight)

if(IIF_BUILD_TESTS)
  iif_add_test(relight_test SOURCES relight_test.cpp LIBS iif_relight)
  iif_add_test(relight_true_emitters_node_test SOURCES true_emitters_node_test.cpp LIBS iif::nodes_whole)
  iif_add_test(relight_compare_input_node_test SOURCES compare_input_node_test.cpp LIBS iif::nodes_whole)
endif()

iif_add_nodes(
  ${CMAKE_CURRENT_SOURCE_DIR}/relight_node.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/relight_truth_node.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/true_emitters_node.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/relight_compare_node.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/compare_input_node.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/reference_frames_node.cpp)
