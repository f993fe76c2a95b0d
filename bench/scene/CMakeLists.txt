iif_add_bench(scene_load_bench SOURCES scene_load_bench.cpp LIBS iif_scene)
iif_add_bench(colmap_pose_study SOURCES colmap_pose_study.cpp LIBS iif_scene iif_synth)
