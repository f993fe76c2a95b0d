# Domain code, one library per area (the areas are floors: nodes/floors.json, docs/architecture.md), plus
# one `iif_nodes` library holding every node recipe. Executables link iif_nodes whole-archive
# (iif::nodes_whole) so that the static node registrations are kept by the linker.
add_library(iif_nodes STATIC builtin.cpp)
target_include_directories(iif_nodes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(iif_nodes PUBLIC iif_engine PRIVATE iif_warnings)

add_library(iif_nodes_whole INTERFACE)
target_link_libraries(iif_nodes_whole INTERFACE "$<LINK_LIBRARY:WHOLE_ARCHIVE,iif_nodes>")
add_library(iif::nodes_whole ALIAS iif_nodes_whole)

# Lowest floor first, so that an area's `if(TARGET ...)` sees every area below it.
foreach(area core io scene render synth fusion calib learn ipt export eval relight)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()

# The SDK's domain component: cmake/iif_domain_sdk.cmake.
include(${PROJECT_SOURCE_DIR}/cmake/iif_domain_sdk.cmake)
