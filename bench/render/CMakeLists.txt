# Path-tracer ray throughput against raw Embree (docs/benchmarks.md, "Rendering").
iif_add_bench(render_bench SOURCES render_bench.cpp LIBS iif_render)
# Scene + our render for the Cycles comparison (bench/validation/cycles_compare.py).
iif_add_bench(render_validation_scene SOURCES validation_scene.cpp LIBS iif_render nlohmann_json::nlohmann_json)
# Our path tracer on a Cycles benchmark room from its true materials (bench/cycles/brdf_mismatch.py).
iif_add_bench(cycles_room_render SOURCES cycles_room_render.cpp LIBS iif_render iif_scene nlohmann_json::nlohmann_json)
