# End-to-end tests across areas (each one a few seconds).
iif_add_test(scene_roundtrip_test SOURCES scene_roundtrip_test.cpp LIBS iif_scene iif_synth iif_render LABELS integration)
iif_add_test(pipeline_test SOURCES pipeline_test.cpp LIBS iif::nodes_whole TinyGLTF::TinyGLTF LABELS integration)
iif_add_test(colmap_pipeline_test SOURCES colmap_pipeline_test.cpp LIBS iif::nodes_whole LABELS integration)
