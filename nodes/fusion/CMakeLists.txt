# Fusion: prior import, segments, affine alignment, Laplace fit, baselines, material fields/maps,
# and a MaterialField baked into per-triangle tiles (triangle_atlas, atlas_bake, baked_materials:
# shared by the transport cache, the render evaluation, relighting and the glTF export above).
add_library(iif_fusion STATIC
  candidates.cpp
  segments.cpp
  alignment.cpp
  material_field.cpp
  material_maps.cpp
  laplace_kernel.cpp
  laplace.cpp
  candidate_import.cpp
  segment_builder.cpp
  alignment_init.cpp
  baseline_fields.cpp
  material_render.cpp
  triangle_atlas.cpp
  atlas_bake.cpp
  baked_materials.cpp)
target_include_directories(iif_fusion PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(iif_fusion PUBLIC iif_scene iif_core PRIVATE iif_warnings)
if(TARGET iif_render)
  target_link_libraries(iif_fusion PUBLIC iif_render)
endif()
target_link_libraries(iif_nodes PUBLIC iif_fusion)
# The Laplace forward kernel is also the NGP trainer's per-ray forward pass: compile it with the
# floating-point contraction iif_learn uses (see nodes/learn/CMakeLists.txt), so moving it here
# did not change the trainer's arithmetic on targets with FMA.
set_source_files_properties(laplace_kernel.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=fast)

iif_add_nodes(
  import_candidates_node.cpp
  segments_node.cpp
  affine_align_node.cpp
  laplace_fit_node.cpp
  raw_candidate_node.cpp
  per_object_mean_node.cpp
  per_texel_mean_node.cpp
  parametric_only_node.cpp
  render_maps_node.cpp)

if(IIF_BUILD_TESTS)
  iif_add_test(fusion_values_test SOURCES values_test.cpp LIBS iif_fusion)
  iif_add_test(fusion_laplace_test SOURCES laplace_test.cpp LIBS iif_fusion)
  iif_add_test(fusion_alignment_init_test SOURCES alignment_init_test.cpp LIBS iif_fusion)
  iif_add_test(fusion_candidate_import_test SOURCES candidate_import_test.cpp LIBS iif_fusion)
  iif_add_test(fusion_segment_builder_test SOURCES segment_builder_test.cpp LIBS iif_fusion)
  iif_add_test(fusion_baseline_fields_test SOURCES baseline_fields_test.cpp LIBS iif_fusion)
  iif_add_test(triangle_atlas_test SOURCES triangle_atlas_test.cpp LIBS iif_fusion)
  iif_add_test(fusion_material_render_test SOURCES material_render_test.cpp LIBS iif_fusion)
  iif_add_test(fusion_nodes_test SOURCES fusion_nodes_test.cpp LIBS iif::nodes_whole)
endif()
