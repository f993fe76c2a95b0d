find_package(tinyobjloader REQUIRED)
iif_find_openimageio()
add_library(iif_scene STATIC scene.cpp load_common.cpp mesh_load.cpp fipt_loader.cpp nerfstudio_loader.cpp
            colmap_model.cpp colmap_camera.cpp colmap_loader.cpp mesh_components.cpp scene_layout.cpp
            colmap_export.cpp brackets.cpp exif_exposure.cpp)
target_include_directories(iif_scene PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(iif_scene PUBLIC iif_core iif_io nlohmann_json::nlohmann_json
                      PRIVATE tinyobjloader::tinyobjloader OpenImageIO::OpenImageIO iif_warnings)
target_link_libraries(iif_nodes PUBLIC iif_scene)
iif_add_nodes(${CMAKE_CURRENT_SOURCE_DIR}/load_fipt_node.cpp ${CMAKE_CURRENT_SOURCE_DIR}/load_nerfstudio_node.cpp
              ${CMAKE_CURRENT_SOURCE_DIR}/load_colmap_node.cpp ${CMAKE_CURRENT_SOURCE_DIR}/load_scene_node.cpp)

if(IIF_BUILD_TESTS)
  iif_add_test(scene_load_common_test SOURCES load_common_test.cpp LIBS iif_scene)
  iif_add_test(scene_mesh_load_test SOURCES mesh_load_test.cpp LIBS iif_scene)
  iif_add_test(scene_fipt_loader_test SOURCES fipt_loader_test.cpp LIBS iif_scene)
  iif_add_test(scene_nerfstudio_loader_test SOURCES nerfstudio_loader_test.cpp LIBS iif_scene OpenImageIO::OpenImageIO)
  iif_add_test(scene_colmap_model_test SOURCES colmap_model_test.cpp LIBS iif_scene)
  iif_add_test(scene_colmap_loader_test SOURCES colmap_loader_test.cpp LIBS iif_scene OpenImageIO::OpenImageIO)
  iif_add_test(scene_layout_test SOURCES scene_layout_test.cpp LIBS iif_scene)
  iif_add_test(scene_mesh_components_test SOURCES mesh_components_test.cpp LIBS iif_scene)
  iif_add_test(scene_exif_exposure_test SOURCES exif_exposure_test.cpp LIBS iif_scene OpenImageIO::OpenImageIO)
  # The node recipes are compiled into the test itself, so it does not need every area's nodes.
  iif_add_test(scene_load_nodes_test SOURCES load_nodes_test.cpp load_fipt_node.cpp load_nerfstudio_node.cpp
               load_colmap_node.cpp load_scene_node.cpp LIBS iif_scene)
endif()
