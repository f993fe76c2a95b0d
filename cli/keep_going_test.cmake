# `iif run` keeps going when a node fails (docs/cli.md): the failure cancels only its dependants,
# the independent branch runs and is cached, the exit status is 1, the terminal and the report
# name the failure, and a re-run computes nothing that is already cached. `--fail-fast` is
# accepted and fails the run too. Run by ctest (cli.keep_going) with -DIIF=... -DWORK=...
file(REMOVE_RECURSE ${WORK})
execute_process(COMMAND ${IIF} scene make --preset tiny --out ${WORK}/scene --no-priors RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "iif scene make failed (${rc})")
endif()
file(WRITE ${WORK}/graph.json [=[
{"vars": {"dir": null},
 "nodes": [
  {"id": "good", "type": "scene.load_fipt", "params": {"path": "${dir}/scene"}},
  {"id": "bad", "type": "scene.load_fipt", "params": {"path": "${dir}/no_such_scene"}},
  {"id": "good_gbuffer", "type": "render.gbuffer", "inputs": {"scene": "good.scene"}},
  {"id": "bad_gbuffer", "type": "render.gbuffer", "inputs": {"scene": "bad.scene"}}
 ],
 "outputs": {"good": "good_gbuffer.gbuffers", "bad": "bad_gbuffer.gbuffers"}}
]=])
function(run_graph report extra)
  execute_process(COMMAND ${IIF} run ${WORK}/graph.json --set dir=${WORK} --cache ${WORK}/cache --out ${WORK}/out
                          --report ${report} ${extra}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  set(rc ${rc} PARENT_SCOPE)
  set(log "${out}${err}" PARENT_SCOPE)
endfunction()
function(status_of report node var)
  file(READ ${report} json)
  string(JSON n LENGTH "${json}" nodes)
  math(EXPR last "${n} - 1")
  foreach(i RANGE ${last})
    string(JSON id GET "${json}" nodes ${i} id)
    if(id STREQUAL node)
      string(JSON st GET "${json}" nodes ${i} status)
      set(${var} ${st} PARENT_SCOPE)
      return()
    endif()
  endforeach()
  message(FATAL_ERROR "${report}: no node '${node}'")
endfunction()

run_graph(${WORK}/first.json "")
if(NOT rc EQUAL 1)
  message(FATAL_ERROR "a run with a failing node exited ${rc}, expected 1: ${log}")
endif()
if(NOT log MATCHES "bad" OR NOT log MATCHES "no_such_scene")
  message(FATAL_ERROR "the terminal does not name the failing node and its cause: ${log}")
endif()
foreach(pair "good;ran" "good_gbuffer;ran" "bad;failed" "bad_gbuffer;cancelled")
  list(GET pair 0 node)
  list(GET pair 1 want)
  status_of(${WORK}/first.json ${node} st)
  if(NOT st STREQUAL want)
    message(FATAL_ERROR "first run: node ${node} is '${st}', expected '${want}'")
  endif()
endforeach()

run_graph(${WORK}/second.json "")
status_of(${WORK}/second.json good_gbuffer st)
if(NOT rc EQUAL 1 OR NOT st STREQUAL "cached")
  message(FATAL_ERROR "re-run: exit ${rc}, good_gbuffer '${st}' (expected 1 and cached)")
endif()

run_graph(${WORK}/third.json "--fail-fast")
if(NOT rc EQUAL 1)
  message(FATAL_ERROR "--fail-fast run exited ${rc}, expected 1: ${log}")
endif()
file(REMOVE_RECURSE ${WORK})
