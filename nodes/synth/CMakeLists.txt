# Synthetic indoor data set: procedural room, camera placement, rendering into the FIPT/IIF
# layout, and the simulated single-view priors. Nodes (synth.*) join iif_nodes.
add_library(iif_synth STATIC
  procedural.cpp mesh_builder.cpp materials.cpp room.cpp cameras.cpp priors.cpp prior_hard.cpp calibration.cpp dataset.cpp
  scene_priors.cpp truth.cpp)
target_include_directories(iif_synth PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(iif_synth PUBLIC iif_render iif_core iif_io TBB::tbb PRIVATE iif_warnings)
target_link_libraries(iif_nodes PUBLIC iif_synth)
iif_add_nodes(${CMAKE_CURRENT_SOURCE_DIR}/make_scene_node.cpp)

if(IIF_BUILD_TESTS)
  iif_add_test(synth_procedural_test SOURCES procedural_test.cpp LIBS iif_synth)
  iif_add_test(synth_room_test SOURCES room_test.cpp LIBS iif_synth)
  iif_add_test(synth_priors_test SOURCES priors_test.cpp LIBS iif_synth)
  iif_add_test(synth_dataset_test SOURCES dataset_test.cpp LIBS iif_synth)
  iif_add_test(synth_scene_priors_test SOURCES scene_priors_test.cpp LIBS iif_synth)
endif()
