iif_add_bench(engine_bench SOURCES engine_bench.cpp LIBS iif_engine benchmark::benchmark)
