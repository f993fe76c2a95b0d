# Distribution-matching benchmark: throughput vs the PyTorch reference, scaling with levels /
# table size / batch, dense vs lazy Adam accuracy. Results: docs/benchmarks.md.
iif_add_bench(learn_ngp_bench SOURCES ngp_bench.cpp LIBS iif_learn)
target_compile_definitions(learn_ngp_bench PRIVATE IIF_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
