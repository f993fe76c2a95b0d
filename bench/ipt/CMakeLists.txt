# Transport-cache ray throughput against raw Embree rtcIntersect1 on the same scene and rays
# (docs/benchmarks.md, "Inverse path tracing"), and the lighting-solve method comparison.
find_package(embree 3 REQUIRED)
iif_add_bench(ipt_cache_bench SOURCES cache_bench.cpp LIBS iif_ipt embree)
