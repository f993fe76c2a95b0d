# Synthetic data set: time to make each preset, coverage, exposure and prior calibration.
iif_add_bench(synth_make_scene_bench SOURCES make_scene_bench.cpp LIBS iif_synth)
iif_add_bench(synth_spp_noise_bench SOURCES spp_noise_bench.cpp LIBS iif_synth)
iif_add_bench(synth_truth_spp_bench SOURCES truth_spp_bench.cpp LIBS iif_synth)
iif_add_bench(synth_prior_calibration_bench SOURCES prior_calibration_bench.cpp LIBS iif_synth)
