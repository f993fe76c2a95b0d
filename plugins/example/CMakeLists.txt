# An out-of-tree iif plugin, built the way a third party builds one: against the installed SDK,
# both components (example.albedo_tint and example.emitter_power read and return domain values).
#   cmake --install <iif build> --prefix <prefix> --component sdk
#   cmake --install <iif build> --prefix <prefix> --component domain
#   cmake -S plugins/example -B build-example -DCMAKE_PREFIX_PATH=<prefix> && cmake --build build-example
#   iif run plugins/example/example.json --plugin build-example/iif_example.so
cmake_minimum_required(VERSION 3.25)
project(iif_example_plugin LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(iif REQUIRED COMPONENTS domain)

# MODULE: a library meant for dlopen, not for linking. No "lib" prefix: iif_example.so.
add_library(iif_example MODULE example_plugin.cpp example_scale.cpp example_albedo_tint.cpp example_emitter_power.cpp)
# iif::domain: the domain headers (include/iif/domain) on top of iif::engine. A plugin that
# needs only the SDK's own values links iif::engine alone.
target_link_libraries(iif_example PRIVATE iif::domain)
target_compile_options(iif_example PRIVATE -Wall -Wextra)
set_target_properties(iif_example PROPERTIES PREFIX "" CXX_VISIBILITY_PRESET hidden)
