iif_add_bench(scene_load_bench SOURCES scene_load_bench.cpp LIBS iif_scene)
iif_add_bench(colmap_pose_study SOURCES colmap_pose_study.cpp LIBS iif_scene iif_synth)
iif_add_bench(pose_refine_bench SOURCES pose_refine_bench.cpp LIBS iif_scene iif_calib)
