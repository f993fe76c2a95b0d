# Benchmark programs (not tests): one folder per area, each with its own CMakeLists.txt.
find_package(benchmark REQUIRED)
file(GLOB IIF_BENCH_DIRS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${IIF_BENCH_DIRS})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
