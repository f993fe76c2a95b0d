# End-to-end tests across areas (each one a few seconds).
iif_add_test(scene_roundtrip_test SOURCES scene_roundtrip_test.cpp LIBS iif_scene iif_synth iif_render LABELS integration)
iif_add_test(pipeline_test SOURCES pipeline_test.cpp LIBS iif::nodes_whole TinyGLTF::TinyGLTF LABELS integration)
iif_add_test(colmap_pipeline_test SOURCES colmap_pipeline_test.cpp LIBS iif::nodes_whole LABELS integration)
# Real COLMAP on rendered views (skipped where colmap is not installed): tests/integration/colmap_sfm_test.sh.
if(IIF_BUILD_BENCH)  # the test drives bench/scene/colmap_pose_study
  add_test(NAME colmap.sfm_poses
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/colmap_sfm_test.sh $<TARGET_FILE:colmap_pose_study>
            ${CMAKE_BINARY_DIR}/colmap_sfm_test)
  set_tests_properties(colmap.sfm_poses PROPERTIES LABELS "integration;colmap" TIMEOUT 600 SKIP_RETURN_CODE 77)
endif()
# bench/family/bracket.py (the protocol's --inputs ldr-bracket) on a tiny generator scene; where
# benchmarks are built, the same capture also as JPEG photos in a COLMAP folder (colmap_pose_study photos).
set(IIF_BRACKET_TEST_STUDY "")
if(IIF_BUILD_BENCH)
  set(IIF_BRACKET_TEST_STUDY $<TARGET_FILE:colmap_pose_study>)
endif()
add_test(NAME bench.bracket_rederives_the_scenes_ldr
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/bracket_test.py $<TARGET_FILE:iif> ${CMAKE_BINARY_DIR}/bracket_test
          ${IIF_BRACKET_TEST_STUDY})
set_tests_properties(bench.bracket_rederives_the_scenes_ldr PROPERTIES LABELS integration SKIP_RETURN_CODE 77
                     ENVIRONMENT "IIF_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
