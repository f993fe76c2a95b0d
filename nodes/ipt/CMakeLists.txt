# Inverse path tracing (docs/method.md §6-9): surface light field, emitter detection + lighting
# solve, light-transport cache, per-object parameter fit with the camera response. Domain code is
# the iif_ipt library; node recipes (ipt.*) join iif_nodes.
find_package(Imath CONFIG REQUIRED)

add_library(iif_ipt STATIC
  camera_response.cpp
  surface_light_field.cpp
  training_pixels.cpp
  emitter_geometry.cpp
  emitter_detection.cpp
  emitter_columns.cpp
  emitter_reflection.cpp
  nnls.cpp
  lighting_solve.cpp
  lighting_pipeline.cpp
  transport_cache.cpp
  transport_cache_build.cpp
  cache_sampler.cpp
  transport_cache_rays.cpp
  parameter_fit.cpp
  parameter_fit_pipeline.cpp
  fit_guard.cpp
  baked_shading.cpp
  emitter_tint.cpp
  per_object_field.cpp
  albedo_refine.cpp
  albedo_refine_pipeline.cpp
  refine_guard.cpp
  refine_observations.cpp
  refined_albedo_field.cpp
  clipped_emitters.cpp
  brackets.cpp
  shading_points.cpp
  spread_limit.cpp
  slf_completion.cpp
  exposure_response.cpp)
target_include_directories(iif_ipt PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(iif_ipt PUBLIC iif_render iif_fusion iif_scene iif_core TBB::tbb PRIVATE Imath::Imath iif_warnings)
target_link_libraries(iif_nodes PUBLIC iif_ipt)

iif_add_nodes(
  surface_light_field_node.cpp
  lighting_node.cpp
  complete_slf_node.cpp
  exposure_response_node.cpp
  transport_cache_node.cpp
  parameter_fit_node.cpp
  albedo_refine_node.cpp
  true_response_node.cpp)

if(IIF_BUILD_TESTS)
  iif_add_test(ipt_camera_response_test SOURCES camera_response_test.cpp LIBS iif_ipt)
  iif_add_test(ipt_nnls_test SOURCES nnls_test.cpp LIBS iif_ipt)
  iif_add_test(ipt_emitter_detection_test SOURCES emitter_detection_test.cpp LIBS iif_ipt)
  iif_add_test(ipt_surface_light_field_test SOURCES surface_light_field_test.cpp LIBS iif_ipt)
  iif_add_test(ipt_slf_completion_test SOURCES slf_completion_test.cpp LIBS iif_ipt)
  iif_add_test(ipt_exposure_response_test SOURCES exposure_response_test.cpp LIBS iif_ipt)
  iif_add_test(ipt_lighting_solve_test SOURCES lighting_solve_test.cpp LIBS iif_ipt)
  iif_add_test(ipt_transport_cache_test SOURCES transport_cache_test.cpp LIBS iif_ipt)
  iif_add_test(ipt_emitter_reflection_test SOURCES emitter_reflection_test.cpp LIBS iif_ipt)
  iif_add_test(ipt_parameter_fit_test SOURCES parameter_fit_test.cpp LIBS iif_ipt)
  iif_add_test(ipt_fit_guard_test SOURCES fit_guard_test.cpp LIBS iif_ipt)
  iif_add_test(ipt_spread_limit_test SOURCES spread_limit_test.cpp LIBS iif_ipt)
  iif_add_test(ipt_baked_shading_test SOURCES baked_shading_test.cpp LIBS iif_ipt)
  iif_add_test(ipt_emitter_tint_test SOURCES emitter_tint_test.cpp LIBS iif_ipt)
  iif_add_test(ipt_per_object_field_test SOURCES per_object_field_test.cpp LIBS iif_ipt)
  iif_add_test(ipt_render_maps_base_test SOURCES render_maps_base_test.cpp LIBS iif::nodes_whole)
  iif_add_test(ipt_albedo_refine_test SOURCES albedo_refine_test.cpp LIBS iif_ipt)
  iif_add_test(ipt_refine_guard_test SOURCES refine_guard_test.cpp LIBS iif_ipt)
  iif_add_test(ipt_refined_albedo_field_test SOURCES refined_albedo_field_test.cpp LIBS iif_ipt)
  iif_add_test(ipt_refine_observations_test SOURCES refine_observations_test.cpp LIBS iif_ipt)
  iif_add_test(ipt_true_response_node_test SOURCES true_response_node_test.cpp LIBS iif::nodes_whole)
  iif_add_test(ipt_complete_slf_node_test SOURCES complete_slf_node_test.cpp LIBS iif::nodes_whole)
  iif_add_test(ipt_parameter_fit_node_test SOURCES parameter_fit_node_test.cpp LIBS iif::nodes_whole)
  iif_add_test(ipt_exposure_response_node_test SOURCES exposure_response_node_test.cpp LIBS iif::nodes_whole)
  iif_add_test(ipt_lighting_pipeline_test SOURCES lighting_pipeline_test.cpp LIBS iif_ipt)
  iif_add_test(ipt_transport_cache_build_test SOURCES transport_cache_build_test.cpp LIBS iif_ipt)
  iif_add_test(ipt_parameter_fit_pipeline_test SOURCES parameter_fit_pipeline_test.cpp LIBS iif_ipt)
  iif_add_test(ipt_albedo_refine_pipeline_test SOURCES albedo_refine_pipeline_test.cpp LIBS iif_ipt)
  iif_add_test(ipt_clipped_emitters_test SOURCES clipped_emitters_test.cpp LIBS iif_ipt)
  iif_add_test(ipt_brackets_test SOURCES brackets_test.cpp LIBS iif_ipt)
  iif_add_test(ipt_unobserved_emitters_test SOURCES unobserved_emitters_test.cpp LIBS iif_ipt)
  iif_add_test(ipt_lighting_node_test SOURCES lighting_node_test.cpp LIBS iif::nodes_whole iif_synth LABELS stress)
endif()
