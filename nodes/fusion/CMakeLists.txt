# Fusion: prior import, segments, affine alignment, Laplace fit, baselines, material fields/maps.
add_library(iif_fusion STATIC
  candidates.cpp
  segments.cpp
  alignment.cpp
  material_field.cpp)
target_include_directories(iif_fusion PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(iif_fusion PUBLIC iif_scene iif_core PRIVATE iif_warnings)
if(TARGET iif_render)
  target_link_libraries(iif_fusion PUBLIC iif_render)
endif()
target_link_libraries(iif_nodes PUBLIC iif_fusion)

if(IIF_BUILD_TESTS)
  iif_add_test(fusion_values_test SOURCES values_test.cpp LIBS iif_fusion)
endif()
