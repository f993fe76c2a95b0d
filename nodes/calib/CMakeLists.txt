# Calibration against the mesh: camera poses refined by multi-view photometric consistency
# (calib/pose_refine.h). Nodes (calib.*) join iif_nodes; the domain code is the iif_calib library.
add_library(iif_calib STATIC pose_refine.cpp)
target_include_directories(iif_calib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(iif_calib PUBLIC iif_render iif_scene TBB::tbb PRIVATE iif_warnings)
target_link_libraries(iif_nodes PUBLIC iif_calib)
iif_add_nodes(${CMAKE_CURRENT_SOURCE_DIR}/refine_poses_node.cpp)

if(IIF_BUILD_TESTS)
  iif_add_test(calib_pose_refine_test SOURCES pose_refine_test.cpp LIBS iif_calib)
  # The node file is compiled into the test too, so the test does not depend on every other area.
  iif_add_test(calib_refine_poses_node_test SOURCES refine_poses_node_test.cpp refine_poses_node.cpp LIBS iif_calib)
endif()
