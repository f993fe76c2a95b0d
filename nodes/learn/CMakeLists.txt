# Learning: hash-grid encoding, MLP, Adam, the Laplace losses, the NGP distribution-matching
# trainer (docs/method.md §4-5) and its problem from a scene's inputs (ngp_problem: training pixels,
# scene cube, Embree or G-buffer rays), and its node, fusion.ngp_match (ngp_match_node.cpp: the node id
# keeps the fusion prefix of the stage it belongs to; the file is here because it drives the trainer).
add_library(iif_learn STATIC
  hash_grid.cpp
  mlp.cpp
  adam.cpp
  laplace.cpp
  ngp_model.cpp
  ngp_trainer.cpp
  ngp_field.cpp
  ngp_budget.cpp
  ngp_problem.cpp)
target_include_directories(iif_learn PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(iif_learn PUBLIC iif_core iif_fusion iif_render TBB::tbb PRIVATE iif_warnings)
# Let the compiler fuse multiply-adds where the target has FMA (results stay deterministic for a
# given build and thread count). No -march: shipped builds must run on any x86-64.
target_compile_options(iif_learn PRIVATE -ffp-contract=fast)
target_link_libraries(iif_nodes PUBLIC iif_learn)

if(IIF_BUILD_TESTS)
  foreach(t hash_grid mlp adam laplace ngp_trainer ngp_field ngp_budget ngp_problem)
    iif_add_test(learn_${t}_test SOURCES ${t}_test.cpp LIBS iif_learn)
  endforeach()
endif()

iif_add_nodes(${CMAKE_CURRENT_SOURCE_DIR}/ngp_match_node.cpp)
if(IIF_BUILD_TESTS AND TARGET iif_render)
  # The node file is compiled into its test, so the test does not depend on every other area.
  iif_add_test(learn_ngp_match_node_test SOURCES ngp_match_node_test.cpp ngp_match_node.cpp
               LIBS iif_learn iif_render)
endif()
