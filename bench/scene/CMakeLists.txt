iif_add_bench(scene_load_bench SOURCES scene_load_bench.cpp LIBS iif_scene)
