# `iif run --verify` compares outputs without their timing fields (engine/include/iif/verify.h):
# synth.make_scene's report holds seconds_render / seconds_total, which differ on every run, and
# must not be flagged; the exit status is 0 and the run says every node matches.
# Run by ctest (cli.verify_ignores_timings) with -DIIF=... -DWORK=...
file(REMOVE_RECURSE ${WORK})
file(WRITE ${WORK}/graph.json [=[
{"nodes": [{"id": "scene", "type": "synth.make_scene", "params": {"preset": "tiny", "views": 2, "spp": 4}}],
 "outputs": {"report": "scene.report"}}
]=])
execute_process(COMMAND ${IIF} run ${WORK}/graph.json --cache ${WORK}/cache --quiet RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "first run failed (${rc}): ${err}")
endif()
execute_process(COMMAND ${IIF} run ${WORK}/graph.json --cache ${WORK}/cache --verify --quiet --report ${WORK}/report.json
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT err MATCHES "every recomputed node matches its cache entry")
  message(FATAL_ERROR "--verify flagged synth.make_scene (${rc}): ${err}")
endif()
file(READ ${WORK}/report.json report)
string(JSON status GET "${report}" nodes 0 status)
if(NOT status STREQUAL "ran")
  message(FATAL_ERROR "--verify did not recompute the node (status ${status})")
endif()
message(STATUS "--verify recomputed synth.make_scene and ignored its timing fields")
