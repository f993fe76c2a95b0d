# Engine tests: small test nodes (test_nodes.cpp) exercise the engine without domain code, so these
# build and run in the engine-only sanitizer job (-DIIF_ENGINE_ONLY=ON -DIIF_SANITIZE=ON).
add_library(iif_engine_testnodes STATIC test_nodes.cpp)
target_include_directories(iif_engine_testnodes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(iif_engine_testnodes PUBLIC iif_engine PRIVATE iif_warnings)

# A tiny runner (graph + cache folder -> outputs) for the tests that need separate processes.
add_executable(iif_engine_test_runner engine_test_runner.cpp)
target_link_libraries(iif_engine_test_runner PRIVATE iif_engine_testnodes TBB::tbb iif_warnings)
set_target_properties(iif_engine_test_runner PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)

# Plugins built in the test tree: a good one, one with the same node id, one built for another ABI,
# and three whose build information claims another nlohmann-json, SDK minor or C++ library.
foreach(p plugin_good plugin_dup plugin_bad_abi)
  add_library(iif_test_${p} MODULE plugins/${p}.cpp)
  target_link_libraries(iif_test_${p} PRIVATE iif_engine iif_warnings)
  set_target_properties(iif_test_${p} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests/plugins PREFIX "")
endforeach()
foreach(bad json sdk stdlib)
  add_library(iif_test_plugin_bad_${bad} MODULE plugins/plugin_bad_build.cpp)
  string(TOUPPER ${bad} BAD)
  target_compile_definitions(iif_test_plugin_bad_${bad} PRIVATE IIF_TEST_BAD_${BAD})
  target_link_libraries(iif_test_plugin_bad_${bad} PRIVATE iif_engine iif_warnings)
  set_target_properties(iif_test_plugin_bad_${bad} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests/plugins PREFIX "")
endforeach()

iif_add_test(engine_graph_test SOURCES graph_test.cpp LIBS iif_engine_testnodes LABELS engine)
iif_add_test(engine_graph_include_test SOURCES graph_include_test.cpp LIBS iif_engine_testnodes LABELS engine)
iif_add_test(engine_executor_test SOURCES executor_test.cpp LIBS iif_engine_testnodes TBB::tbb LABELS engine)
iif_add_test(engine_executor_failure_test SOURCES executor_failure_test.cpp LIBS iif_engine_testnodes LABELS engine)
# The planner on its own: an internal header of the engine (engine/src/planner.h), not the SDK.
iif_add_test(engine_planner_test SOURCES planner_test.cpp LIBS iif_engine_testnodes LABELS engine)
target_include_directories(engine_planner_test PRIVATE ${CMAKE_SOURCE_DIR}/engine/src)
iif_add_test(engine_cache_test SOURCES cache_test.cpp LIBS iif_engine_testnodes LABELS engine)
target_compile_definitions(engine_cache_test PRIVATE IIF_TEST_RUNNER="$<TARGET_FILE:iif_engine_test_runner>")
add_dependencies(engine_cache_test iif_engine_test_runner)
iif_add_test(engine_cache_lock_test SOURCES cache_lock_test.cpp LIBS iif_engine_testnodes LABELS engine)
target_compile_definitions(engine_cache_lock_test PRIVATE IIF_TEST_RUNNER="$<TARGET_FILE:iif_engine_test_runner>")
add_dependencies(engine_cache_lock_test iif_engine_test_runner)
iif_add_test(engine_plugin_test SOURCES plugin_test.cpp LIBS iif_engine_testnodes LABELS engine)
target_compile_definitions(engine_plugin_test PRIVATE
  IIF_PLUGIN_GOOD="$<TARGET_FILE:iif_test_plugin_good>"
  IIF_PLUGIN_DUP="$<TARGET_FILE:iif_test_plugin_dup>"
  IIF_PLUGIN_BAD_ABI="$<TARGET_FILE:iif_test_plugin_bad_abi>"
  IIF_PLUGIN_BAD_JSON="$<TARGET_FILE:iif_test_plugin_bad_json>"
  IIF_PLUGIN_BAD_SDK="$<TARGET_FILE:iif_test_plugin_bad_sdk>"
  IIF_PLUGIN_BAD_STDLIB="$<TARGET_FILE:iif_test_plugin_bad_stdlib>")
add_dependencies(engine_plugin_test iif_test_plugin_good iif_test_plugin_dup iif_test_plugin_bad_abi
  iif_test_plugin_bad_json iif_test_plugin_bad_sdk iif_test_plugin_bad_stdlib)
iif_add_test(engine_sweep_test SOURCES sweep_test.cpp LIBS iif_engine_testnodes LABELS engine)
iif_add_test(engine_slurm_script_test SOURCES slurm_script_test.cpp LIBS iif_engine LABELS engine)
iif_add_test(engine_values_test SOURCES values_test.cpp LIBS iif_engine_testnodes LABELS engine)
iif_add_test(engine_param_binding_test SOURCES param_binding_test.cpp LIBS iif_engine LABELS engine)

# The floors of nodes/<area>/ (nodes/floors.json, docs/architecture.md): no include, CMake source
# or link against the order; and the check itself fails on trees that break each rule. Source
# scans only, so they run in the engine-only build too.
add_test(NAME engine.include_floors
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/include_floors_check.py --root ${CMAKE_SOURCE_DIR})
add_test(NAME engine.include_floors_self_test
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/include_floors_check.py --self-test)
set_tests_properties(engine.include_floors engine.include_floors_self_test PROPERTIES LABELS engine)

# The example plugin built out of tree against the installed SDK (components sdk and domain)
# and run through the CLI: example.scale twice, example.albedo_tint and example.emitter_power
# between built-in nodes twice each (plugin_domain_check.py), a plugin of CameraResponse and
# MaterialMaps (plugins/plugin_domain_values.cpp); and docs/plugins.md shows the example's files
# as they are.
if(NOT IIF_ENGINE_ONLY)
  add_test(NAME plugin.example_out_of_tree
    COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
            -DIIF=$<TARGET_FILE:iif> -DWORK=${CMAKE_BINARY_DIR}/plugin_example_test -DPYTHON=/usr/bin/python3
            -P ${CMAKE_CURRENT_SOURCE_DIR}/plugin_install_test.cmake)
  set_tests_properties(plugin.example_out_of_tree PROPERTIES LABELS plugin TIMEOUT 300)
endif()

# The iif program end to end (needs cli/, so not in the engine-only build).
if(NOT IIF_ENGINE_ONLY)
  iif_add_test(engine_cli_test SOURCES cli_test.cpp LIBS iif_engine LABELS engine)
  target_compile_definitions(engine_cli_test PRIVATE IIF_CLI="$<TARGET_FILE:iif>"
    IIF_PLUGIN_GOOD="$<TARGET_FILE:iif_test_plugin_good>"
    IIF_PLUGIN_BAD_ABI="$<TARGET_FILE:iif_test_plugin_bad_abi>")
  add_dependencies(engine_cli_test iif iif_test_plugin_good iif_test_plugin_bad_abi)
endif()

# The shipped graphs, sweep files (with the set files they reference) and set files validate
# against the built-in nodes: a renamed node or parameter, or a moved set file, fails here
# rather than at the start of an hour-long sweep. ${scene} is only a path to validation.
if(NOT IIF_ENGINE_ONLY)
  file(GLOB IIF_SHIPPED_GRAPHS CONFIGURE_DEPENDS
    ${CMAKE_SOURCE_DIR}/graphs/*.json ${CMAKE_SOURCE_DIR}/graphs/ablations/*.json ${CMAKE_SOURCE_DIR}/graphs/sweeps/*.json)
  list(FILTER IIF_SHIPPED_GRAPHS EXCLUDE REGEX "/make_scene\\.json$")  # makes a scene: takes no ${scene}
  add_test(NAME engine.shipped_graphs_validate
    COMMAND iif validate ${IIF_SHIPPED_GRAPHS} --set scene=/nonexistent/scene)
  add_test(NAME engine.shipped_make_scene_validates COMMAND iif validate ${CMAKE_SOURCE_DIR}/graphs/make_scene.json)
  # A graph written as a variant of iif.json stays one (tests/engine/graph_variant_check.py).
  add_test(NAME engine.refined_poses_graph_is_iif_plus_poses
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/graph_variant_check.py --iif $<TARGET_FILE:iif>
            ${CMAKE_SOURCE_DIR}/graphs/iif.json ${CMAKE_SOURCE_DIR}/graphs/ablations/iif_refined_poses.json)
  set_tests_properties(engine.refined_poses_graph_is_iif_plus_poses PROPERTIES LABELS engine)
  # docs/nodes.md is the generated node reference: regenerated whenever a node changes.
  add_test(NAME engine.nodes_md_is_generated
    COMMAND ${CMAKE_COMMAND} -DIIF=$<TARGET_FILE:iif> -DDOC=${CMAKE_SOURCE_DIR}/docs/nodes.md
            -P ${CMAKE_CURRENT_SOURCE_DIR}/nodes_md_test.cmake)
  set_tests_properties(engine.nodes_md_is_generated PROPERTIES LABELS engine)
  set_tests_properties(engine.shipped_graphs_validate engine.shipped_make_scene_validates PROPERTIES LABELS engine)
  file(GLOB IIF_SHIPPED_SETS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/graphs/sets/*.json)
  foreach(set_file ${IIF_SHIPPED_SETS})
    get_filename_component(set_name ${set_file} NAME_WE)
    add_test(NAME engine.shipped_set_${set_name}_validates
      COMMAND iif validate ${CMAKE_SOURCE_DIR}/graphs/iif.json --set-file ${set_file} --set scene=/nonexistent/scene)
    set_tests_properties(engine.shipped_set_${set_name}_validates PROPERTIES LABELS engine)
  endforeach()
endif()
