# Rendering substrate: Embree 3 ray casting, G-buffers, the shared BRDF, the path tracer and the
# camera response. Nodes (render.*) join iif_nodes; the domain code is the iif_render library.
find_package(embree 3 REQUIRED)

add_library(iif_render STATIC ray_scene.cpp gbuffer.cpp triangle_footprint.cpp brdf.cpp path_tracer.cpp crf.cpp)
target_include_directories(iif_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(iif_render PUBLIC iif_scene embree TBB::tbb PRIVATE iif_warnings)
target_link_libraries(iif_nodes PUBLIC iif_render)

if(IIF_BUILD_TESTS)
  foreach(t ray_scene gbuffer triangle_footprint brdf path_sampler path_tracer crf)
    iif_add_test(render_${t}_test SOURCES ${t}_test.cpp LIBS iif_render)
  endforeach()
endif()

iif_add_nodes(${CMAKE_CURRENT_SOURCE_DIR}/gbuffer_node.cpp)
if(IIF_BUILD_TESTS)
  # The node file is compiled into the test too, so the test does not depend on every other area.
  iif_add_test(render_gbuffer_node_test SOURCES gbuffer_node_test.cpp gbuffer_node.cpp LIBS iif_render)
endif()
