cmake_minimum_required(VERSION 3.25)
project(iif VERSION 0.1.0 LANGUAGES CXX)

# Release by default: the numeric kernels are useless at -O0.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

option(IIF_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(IIF_BUILD_TESTS "Build the test suites" ON)
option(IIF_BUILD_BENCH "Build the benchmark programs" ON)
option(IIF_ENGINE_ONLY "Build only the domain-agnostic engine (used by the sanitizer CI job)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

if(IIF_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Warnings for our own targets only (applied per target through iif_warnings).
add_library(iif_warnings INTERFACE)
target_compile_options(iif_warnings INTERFACE -Wall -Wextra)

find_package(nlohmann_json 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(Threads REQUIRED)

if(IIF_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

include(cmake/iif_helpers.cmake)

add_subdirectory(engine)
if(NOT IIF_ENGINE_ONLY)
  add_subdirectory(nodes)
  add_subdirectory(cli)
endif()
if(IIF_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(IIF_BUILD_BENCH AND NOT IIF_ENGINE_ONLY)
  add_subdirectory(bench)
endif()
