# docs/nodes.md is generated (`iif nodes --markdown`): it must be what the built iif prints, so a
# node whose schema, doc or version changed without regenerating it fails here.
# cmake -DIIF=... -DDOC=docs/nodes.md -P nodes_md_test.cmake
set(ENV{IIF_PLUGIN_PATH} "")
execute_process(COMMAND ${IIF} nodes --markdown RESULT_VARIABLE rc OUTPUT_VARIABLE generated ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "iif nodes --markdown failed (${rc}): ${err}")
endif()
file(READ ${DOC} committed)
if(NOT generated STREQUAL committed)
  message(FATAL_ERROR "${DOC} is out of date; regenerate it: build/bin/iif nodes --markdown > docs/nodes.md")
endif()
