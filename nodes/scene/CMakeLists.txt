add_library(iif_scene STATIC scene.cpp)
target_include_directories(iif_scene PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(iif_scene PUBLIC iif_core PRIVATE iif_warnings)
target_link_libraries(iif_nodes PUBLIC iif_scene)
