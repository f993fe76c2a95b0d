# An out-of-tree iif plugin, built the way a third party builds one: against the installed SDK.
#   cmake --install <iif build> --prefix <prefix> --component sdk
#   cmake -S plugins/example -B build-example -DCMAKE_PREFIX_PATH=<prefix> && cmake --build build-example
#   iif run plugins/example/example.json --plugin build-example/iif_example.so
cmake_minimum_required(VERSION 3.25)
project(iif_example_plugin LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(iif REQUIRED)

# MODULE: a library meant for dlopen, not for linking. No "lib" prefix: iif_example.so.
add_library(iif_example MODULE example_scale.cpp)
target_link_libraries(iif_example PRIVATE iif::engine)
target_compile_options(iif_example PRIVATE -Wall -Wextra)
set_target_properties(iif_example PROPERTIES PREFIX "" CXX_VISIBILITY_PRESET hidden)
