# Path-tracer ray throughput against raw Embree (docs/benchmarks.md, "Rendering").
iif_add_bench(render_bench SOURCES render_bench.cpp LIBS iif_render)
