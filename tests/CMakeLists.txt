# Engine tests and end-to-end tests. Domain unit tests live beside their code in nodes/<area>/.
foreach(dir engine integration)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
