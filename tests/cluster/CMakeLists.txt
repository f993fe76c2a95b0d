# The Slurm path on a real one-node cluster (scripts/slurm-local.sh): `iif sweep --slurm`,
# --collect, cancellation and re-submission, and `iif batch --slurm`, each compared with the same
# run done locally. Skipped (exit 77) only where the slurm-wlm / munge binaries are missing; CI
# installs them (scripts/install-deps.sh), so there it runs. RUN_SERIAL: its array tasks need the
# machine's cores, and its timing should not depend on what else ctest runs.
add_test(NAME cluster.slurm_sweep
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm_sweep_test.sh $<TARGET_FILE:iif> ${CMAKE_SOURCE_DIR})
set_tests_properties(cluster.slurm_sweep PROPERTIES LABELS cluster SKIP_RETURN_CODE 77 TIMEOUT 400 RUN_SERIAL TRUE)
