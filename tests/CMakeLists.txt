# Engine tests and end-to-end tests. Domain unit tests live beside their code in nodes/<area>/.
# The engine-only build (sanitizer CI job) has no nodes/ and no cli/, so only tests/engine there.
set(IIF_TEST_DIRS engine)
if(NOT IIF_ENGINE_ONLY)
  list(APPEND IIF_TEST_DIRS integration cluster)
endif()
foreach(dir ${IIF_TEST_DIRS})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
