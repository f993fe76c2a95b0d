# Transport-cache ray throughput against raw Embree rtcIntersect1 on the same scene and rays
# (docs/benchmarks.md, "Inverse path tracing"), and the lighting-solve method comparison.
find_package(embree 3 REQUIRED)
iif_add_bench(ipt_cache_bench SOURCES cache_bench.cpp LIBS iif_ipt embree)
# ipt.lighting on a saturated input (issue 13's stall): time of the node, grouped and capped.
iif_add_bench(ipt_lighting_saturated_bench SOURCES lighting_saturated_bench.cpp LIBS iif::nodes_whole iif_synth)
