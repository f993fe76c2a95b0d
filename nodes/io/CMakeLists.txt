# File formats that are not images: .npy arrays and .ply meshes (strict readers, errors name the file).
add_library(iif_io STATIC npy.cpp ply.cpp)
target_include_directories(iif_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(iif_io PRIVATE iif_warnings)
target_link_libraries(iif_nodes PUBLIC iif_io)

if(IIF_BUILD_TESTS)
  iif_add_test(npy_test SOURCES npy_test.cpp LIBS iif_io)
  iif_add_test(ply_test SOURCES ply_test.cpp LIBS iif_io)
endif()
