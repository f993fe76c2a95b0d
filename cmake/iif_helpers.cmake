# iif_add_test(<name> SOURCES <files...> LIBS <targets...> [LABELS <labels...>])
# One GoogleTest executable per test file, registered with ctest (COLMAP style).
function(iif_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main iif_warnings)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  # LABELS only when given: an empty LABELS value would swallow the next property name.
  set(props ENVIRONMENT "IIF_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
  if(T_LABELS)
    list(APPEND props LABELS "${T_LABELS}")
  endif()
  gtest_discover_tests(${name}
    WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
    PROPERTIES ${props}
    DISCOVERY_TIMEOUT 60)
endfunction()

# iif_add_nodes(<files...>): node recipe files join the one `iif_nodes` library, which
# executables link whole-archive so that every node's static registration is kept.
function(iif_add_nodes)
  target_sources(iif_nodes PRIVATE ${ARGN})
endfunction()

# Debian 12's OpenImageIO config names /usr/include/opencv4 as an include directory even when
# OpenCV is not installed (Debian bug); drop paths that do not exist instead of pulling OpenCV in.
macro(iif_find_openimageio)
  if(NOT TARGET OpenImageIO::OpenImageIO)
    find_package(OpenImageIO REQUIRED)
    foreach(tgt OpenImageIO::OpenImageIO OpenImageIO::OpenImageIO_Util)
      if(TARGET ${tgt})
        get_target_property(_dirs ${tgt} INTERFACE_INCLUDE_DIRECTORIES)
        if(_dirs)
          set(_kept "")
          foreach(d ${_dirs})
            if(EXISTS "${d}" OR d MATCHES "\\$<")
              list(APPEND _kept "${d}")
            endif()
          endforeach()
          set_target_properties(${tgt} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_kept}")
        endif()
      endif()
    endforeach()
  endif()
endmacro()

# iif_add_bench(<name> SOURCES <files...> LIBS <targets...>): a benchmark program in build/bench.
function(iif_add_bench name)
  cmake_parse_arguments(B "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${B_SOURCES})
  target_link_libraries(${name} PRIVATE ${B_LIBS} iif_warnings)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
endfunction()
