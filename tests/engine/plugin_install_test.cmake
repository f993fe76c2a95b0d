# The example plugin, built out of tree against the installed SDK (both components, sdk and
# domain) and run through the iif CLI: example.scale (example.json), and the domain nodes
# example.albedo_tint and example.emitter_power between built-in nodes (plugin_domain_check.py);
# a plugin built against other domain headers is refused. docs/plugins.md shows
# every file of plugins/example/ byte for byte (checked here), and its ParamBinder block
# ("Parameters declared once") builds, as written, with its one-file CMake block:
# cmake -DBUILD_DIR=... -DSOURCE_DIR=... -DIIF=... -DWORK=... -DPYTHON=... -P plugin_install_test.cmake
file(REMOVE_RECURSE ${WORK})
function(run_checked)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
endfunction()
run_checked(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${WORK}/prefix --component sdk)
run_checked(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${WORK}/prefix --component domain)
foreach(f include/iif/node.h include/iif/plugin.h include/iif/version.h include/iif/build_info.h lib/cmake/iif/iifConfig.cmake lib/cmake/iif/iifTargets.cmake
          include/iif/domain/scene/scene.h include/iif/domain/fusion/material_field.h include/iif/domain/fusion/material_maps.h
          include/iif/domain/render/emitters.h include/iif/domain/ipt/values.h include/iif/domain/ipt/camera_response.h
          lib/cmake/iif/iifDomainTargets.cmake)
  if(NOT EXISTS ${WORK}/prefix/${f})
    message(FATAL_ERROR "install is missing ${f}")
  endif()
endforeach()
run_checked(${CMAKE_COMMAND} -S ${SOURCE_DIR}/plugins/example -B ${WORK}/build -G Ninja -DCMAKE_PREFIX_PATH=${WORK}/prefix)
run_checked(${CMAKE_COMMAND} --build ${WORK}/build)
set(plugin ${WORK}/build/iif_example.so)
foreach(i 1 2)
  run_checked(${IIF} run ${SOURCE_DIR}/plugins/example/example.json --plugin ${plugin} --cache ${WORK}/cache
              --report ${WORK}/report${i}.json --out ${WORK}/out --quiet)
endforeach()
file(READ ${WORK}/out/result.json result)
string(STRIP "${result}" result)
if(NOT result STREQUAL "60.0")
  message(FATAL_ERROR "expected 60.0, got ${result}")
endif()
foreach(i 1 2)
  file(READ ${WORK}/report${i}.json report)
  string(JSON n LENGTH "${report}" nodes)
  math(EXPR last "${n} - 1")
  foreach(k RANGE ${last})
    string(JSON status GET "${report}" nodes ${k} status)
    if(i EQUAL 1 AND NOT status STREQUAL "ran")
      message(FATAL_ERROR "first run: node ${k} is ${status}, expected ran")
    endif()
    if(i EQUAL 2 AND NOT status STREQUAL "cached")
      message(FATAL_ERROR "second run: node ${k} is ${status}, expected cached")
    endif()
  endforeach()
endforeach()
message(STATUS "example plugin: built against the installed SDK, ran, and was cached on the second run")

# The domain nodes: example.albedo_tint reads a Scene, wraps a built-in MaterialField, and its
# field kind round-trips the cache; example.emitter_power reads and returns an EmitterSet.
run_checked(${PYTHON} ${SOURCE_DIR}/tests/engine/plugin_domain_check.py --iif ${IIF} --plugin ${plugin}
            --source ${SOURCE_DIR} --work ${WORK}/domain)
message(STATUS "example.albedo_tint: reads the scene, tints the field, and its field kind loads from the disk cache; "
               "example.emitter_power: its power per object and EmitterSet agree with the built-in export, and load from the disk cache")

# The other domain values: a plugin that refers to every out-of-line function of the headers of
# CameraResponse and MaterialMaps loads (dlopen RTLD_NOW: an unexported one is 'undefined symbol'),
# reads the scene's true response (ipt.true_response) and returns a MaterialMaps of its own.
file(COPY ${SOURCE_DIR}/tests/engine/plugins/plugin_domain_values.cpp DESTINATION ${WORK}/domain_values)
file(WRITE ${WORK}/domain_values/CMakeLists.txt "cmake_minimum_required(VERSION 3.25)
project(domain_values LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(iif REQUIRED COMPONENTS domain)
add_library(domain_values MODULE plugin_domain_values.cpp)
target_link_libraries(domain_values PRIVATE iif::domain)
target_compile_options(domain_values PRIVATE -Wall -Wextra -Werror)
set_target_properties(domain_values PROPERTIES PREFIX \"\" CXX_VISIBILITY_PRESET hidden)
")
run_checked(${CMAKE_COMMAND} -S ${WORK}/domain_values -B ${WORK}/domain_values_build -G Ninja -DCMAKE_PREFIX_PATH=${WORK}/prefix)
run_checked(${CMAKE_COMMAND} --build ${WORK}/domain_values_build)
file(WRITE ${WORK}/domain_values.json [=[{"vars": {"scene": null},
 "nodes": [{"id": "scene", "type": "scene.load_fipt", "params": {"path": "${scene}"}},
  {"id": "crf", "type": "ipt.true_response", "inputs": {"scene": "scene.scene"}},
  {"id": "probe", "type": "probe.domain_values", "inputs": {"crf": "crf.camera_response"}}],
 "outputs": {"error": "probe.error"}}]=])
run_checked(${IIF} run ${WORK}/domain_values.json --plugin ${WORK}/domain_values_build/domain_values.so
            --set scene=${WORK}/domain/scene --no-cache --out ${WORK}/domain_values_out --quiet)
file(READ ${WORK}/domain_values_out/error.json error)
string(STRIP "${error}" error)
if(NOT error MATCHES "^[0-9.e+-]+$" OR error GREATER 1e-4)
  message(FATAL_ERROR "probe.domain_values: the true response's f(f^-1(y)) - y is ${error}, expected below 1e-4")
endif()
message(STATUS "a plugin using CameraResponse and MaterialMaps loads and runs (f(f^-1(y)) - y at most ${error})")

# A plugin built against other domain headers does not load: the same SDK, but with the guard
# that iif::domain compiles into every plugin naming another identity of the domain headers.
file(COPY ${WORK}/prefix/ DESTINATION ${WORK}/stale_prefix)
file(READ ${WORK}/stale_prefix/lib/cmake/iif/iif_domain_guard.cpp guard)
string(REGEX REPLACE "iif_domain_headers_[0-9a-f]+" "iif_domain_headers_0123456789abcdef" guard "${guard}")
file(WRITE ${WORK}/stale_prefix/lib/cmake/iif/iif_domain_guard.cpp "${guard}")
file(WRITE ${WORK}/stale/stale.cpp "#include <iif/plugin.h>\nIIF_PLUGIN(registry) { (void)registry; }\n")
file(WRITE ${WORK}/stale/CMakeLists.txt "cmake_minimum_required(VERSION 3.25)
project(stale LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(iif REQUIRED COMPONENTS domain)
add_library(stale MODULE stale.cpp)
target_link_libraries(stale PRIVATE iif::domain)
set_target_properties(stale PROPERTIES PREFIX \"\" CXX_VISIBILITY_PRESET hidden)
")
run_checked(${CMAKE_COMMAND} -S ${WORK}/stale -B ${WORK}/stale_build -G Ninja -DCMAKE_PREFIX_PATH=${WORK}/stale_prefix)
run_checked(${CMAKE_COMMAND} --build ${WORK}/stale_build)
execute_process(COMMAND ${IIF} nodes --plugin ${WORK}/stale_build/stale.so RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT "${out}${err}" MATCHES "undefined symbol: iif_domain_headers_0123456789abcdef \\(the plugin was built against the domain headers of another iif build")
  message(FATAL_ERROR "a plugin built against other domain headers: expected exit 2 and the reason, got ${rc}: ${out}${err}")
endif()
message(STATUS "a plugin built against other domain headers is refused, with the reason")

# The first ```<lang> block of docs/plugins.md after the text `after` (empty: from the top).
file(READ ${SOURCE_DIR}/docs/plugins.md doc)
function(doc_block lang out)
  set(text "${doc}")
  if(ARGC GREATER 2)
    string(FIND "${text}" "${ARGV2}" from)
    if(from EQUAL -1)
      message(FATAL_ERROR "docs/plugins.md has no '${ARGV2}'")
    endif()
    string(SUBSTRING "${text}" ${from} -1 text)
  endif()
  string(FIND "${text}" "```${lang}\n" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "docs/plugins.md has no ```${lang} block")
  endif()
  string(LENGTH "```${lang}\n" open)
  math(EXPR at "${at} + ${open}")
  string(SUBSTRING "${text}" ${at} -1 rest)
  string(FIND "${rest}" "\n```" end)
  math(EXPR end "${end} + 1")
  string(SUBSTRING "${rest}" 0 ${end} block)
  set(${out} "${block}" PARENT_SCOPE)
endfunction()

# Every file of plugins/example/ appears in docs/plugins.md as the block after the line
# "<!-- file: plugins/example/NAME -->", identical to the file: the doc cannot drift from the
# example that the steps above build and run.
file(GLOB example_files RELATIVE ${SOURCE_DIR}/plugins/example ${SOURCE_DIR}/plugins/example/*)
foreach(name ${example_files})
  set(marker "<!-- file: plugins/example/${name} -->\n")
  string(FIND "${doc}" "${marker}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "docs/plugins.md does not show plugins/example/${name}: add a line '${marker}' and the file's text in the block after it")
  endif()
  string(SUBSTRING "${doc}" ${at} -1 from_marker)
  string(FIND "${from_marker}" "```" fence)
  string(SUBSTRING "${from_marker}" 0 ${fence} between)
  if(NOT between STREQUAL marker)
    message(FATAL_ERROR "docs/plugins.md: the line '<!-- file: plugins/example/${name} -->' must be followed directly by a ``` block")
  endif()
  string(SUBSTRING "${from_marker}" ${fence} -1 from_fence)
  string(FIND "${from_fence}" "\n" eol)
  math(EXPR eol "${eol} + 1")
  string(SUBSTRING "${from_fence}" ${eol} -1 rest)
  string(FIND "${rest}" "\n```" end)
  math(EXPR end "${end} + 1")
  string(SUBSTRING "${rest}" 0 ${end} block)
  file(READ ${SOURCE_DIR}/plugins/example/${name} text)
  if(NOT block STREQUAL text)
    file(WRITE ${WORK}/doc_${name} "${block}")
    message(FATAL_ERROR "docs/plugins.md shows plugins/example/${name} differently from the file; what it shows is in ${WORK}/doc_${name} (diff it with the file)")
  endif()
endforeach()
list(LENGTH example_files n_files)
message(STATUS "docs/plugins.md: shows all ${n_files} files of plugins/example/ as they are")

# The block of "Parameters declared once" (iif/param_binding.h), built with the CMake block of
# "A plugin of one file": it loads, declares the struct's defaults (a float 0.5f as 0.5), and
# fills its options in a run.
doc_block(cpp affine_cpp "### Parameters declared once")
doc_block(cmake one_file_cmake "### A plugin of one file")
file(WRITE ${WORK}/doc_affine/my_plugin.cpp "${affine_cpp}")
file(WRITE ${WORK}/doc_affine/CMakeLists.txt "${one_file_cmake}")
run_checked(${CMAKE_COMMAND} -S ${WORK}/doc_affine -B ${WORK}/doc_affine_build -G Ninja -DCMAKE_PREFIX_PATH=${WORK}/prefix)
run_checked(${CMAKE_COMMAND} --build ${WORK}/doc_affine_build)
set(affine ${WORK}/doc_affine_build/my_plugin.so)
execute_process(COMMAND ${IIF} nodes example.affine --json --plugin ${affine} RESULT_VARIABLE rc OUTPUT_VARIABLE schema)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "iif nodes example.affine failed (${rc})")
endif()
set(expected "a=2.0 b=0.5 repeat=1 rounding=none")
set(got "")
foreach(k 0 1 2 3)
  string(JSON name GET "${schema}" params ${k} name)
  string(JSON def GET "${schema}" params ${k} default)
  list(APPEND got "${name}=${def}")
endforeach()
list(JOIN got " " got)
if(NOT got STREQUAL expected)
  message(FATAL_ERROR "example.affine declares ${got}, expected ${expected}")
endif()
file(WRITE ${WORK}/affine.json [=[{"nodes": [{"id": "x", "type": "core.number", "params": {"value": 3}},
  {"id": "f", "type": "example.affine", "inputs": {"x": "x.out"}, "params": {"repeat": 2, "rounding": "nearest"}}],
 "outputs": {"result": "f.out"}}]=])
run_checked(${IIF} run ${WORK}/affine.json --plugin ${affine} --no-cache --out ${WORK}/affine_out --quiet)
file(READ ${WORK}/affine_out/result.json result)
string(STRIP "${result}" result)
if(NOT result STREQUAL "14.0")  # 2 * 3 + 0.5 = 6.5, 2 * 6.5 + 0.5 = 13.5, rounded
  message(FATAL_ERROR "docs/plugins.md example.affine: expected 14.0, got ${result}")
endif()
message(STATUS "docs/plugins.md: its ParamBinder block builds as written, declares the struct's defaults and runs")
