#!/usr/bin/env bash
# `iif sweep --slurm` and `iif batch --slurm` on a real one-node Slurm cluster
# (scripts/slurm-local.sh), against the same sweep run locally:
#
#   1. a 4-variant sweep of the tiny synthetic scene, 2 array tasks at a time, one shared cache:
#      the collected table equals the local run's (variants, order, metrics, node cache keys),
#      and no disk-cached node ran in two tasks;
#   2. submitting it again submits nothing (every variant has a result);
#   3. the same sweep on a cold cache with one running task cancelled (scancel): the collect
#      step reports that variant as not ok, a re-submission runs only that variant, and the
#      table then equals the local one; no lock or temporary file is left in the cache;
#   4. a batch of two scenes (`iif batch`) locally and on the cluster: equal tables.
#
#   tests/cluster/slurm_sweep_test.sh IIF SOURCE_DIR
#
# Exit 77 (ctest's skip) only when Slurm or munge binaries are missing. The cluster is stopped
# whatever happens; on failure the work folder is kept and the daemons' logs are printed.
set -euo pipefail
iif="${1:?usage: slurm_sweep_test.sh IIF SOURCE_DIR}"
src="${2:?usage: slurm_sweep_test.sh IIF SOURCE_DIR}"
here="$(cd "$(dirname "$0")" && pwd)"

for b in slurmctld slurmd slurmstepd munged sbatch squeue scancel sinfo scontrol; do
  if ! command -v "$b" >/dev/null 2>&1 && [ ! -x "/usr/sbin/$b" ]; then
    echo "SKIP: '$b' is not installed, so there is no Slurm cluster to test against" \
      "(Debian: apt-get install slurm-wlm munge, as scripts/install-deps.sh and CI do)"
    exit 77
  fi
done

work="$(mktemp -d "${TMPDIR:-/tmp}/iif-slurm-test.XXXXXX")"
cluster="$work/cluster"
t0=$SECONDS
say() { echo "[$((SECONDS - t0)) s] $*"; }
fail() { echo "FAIL: $*" >&2; exit 1; }
finish() {
  local rc=$?
  if [ -f "$cluster/.iif-slurm-local" ]; then
    if [ $rc -ne 0 ]; then
      echo "--- cluster logs ($cluster/log) ---" >&2
      tail -n 15 "$cluster"/log/*.log >&2 2>/dev/null || true
    fi
    "$src/scripts/slurm-local.sh" stop "$cluster" || true
  fi
  if [ $rc -eq 0 ]; then rm -rf "$work"; else echo "work folder kept: $work" >&2; fi
  exit $rc
}
trap finish EXIT

eval "$("$src/scripts/slurm-local.sh" start "$cluster")"
say "cluster up (SLURM_CONF=$SLURM_CONF)"

"$iif" scene make --preset tiny --out "$work/scene" >"$work/scene.log" 2>&1 || fail "$(tail -n 5 "$work/scene.log")"
"$iif" scene make --preset tiny --seed 1 --out "$work/scene_b" >"$work/scene.log" 2>&1 || fail "$(tail -n 5 "$work/scene.log")"
say "tiny scenes made"

# Small budgets: each variant takes a few seconds; 2 x 2 variants share their upstream nodes.
budget='"fuse.levels": 8, "fuse.log2_table": 14, "fuse.batch": 4096'
cat >"$work/tiny.sweep.json" <<EOF
{"doc": "the cluster test's sweep: fusion on the tiny scene, 4 variants",
 "base": "$src/graphs/fusion.json",
 "set": {"scene": "$work/scene", $budget},
 "grid": {"candidates.K": [2, 4], "fuse.epochs": [30, 60]},
 "outputs": ["metrics"]}
EOF
sweep="$work/tiny.sweep.json"

"$iif" sweep "$sweep" --out "$work/local" --cache "$work/cache_local" --threads 1 >/dev/null
say "local sweep done"

# 1. The whole sweep through Slurm, two tasks at a time, waiting for the array.
out="$work/slurm"
"$iif" sweep "$sweep" --slurm --max-parallel 2 --cpus 1 --time 10:00 --out "$out" --cache "$work/cache_slurm" \
  --wait | tee "$work/submit1.txt"
grep -q '^#SBATCH --array=0-3%2$' "$out/slurm/array.sbatch" || fail "array line: $(grep array "$out/slurm/array.sbatch")"
grep -q '^#SBATCH --time=10:00$' "$out/slurm/array.sbatch" || fail "no --time line"
for k in 0 1 2 3; do
  ls "$out"/logs/"$k"-*.out >/dev/null 2>&1 || fail "no log of task $k under $out/logs"
done
"$iif" nodes --json >"$work/nodes.json"
/usr/bin/env python3 "$here/compare_sweeps.py" "$work/local" "$out" --ran-once "$work/nodes.json"
say "slurm sweep equals the local one; no disk-cached node was computed by two tasks"

# 2. Nothing left to run.
"$iif" sweep "$sweep" --slurm --out "$out" --cache "$work/cache_slurm" | tee "$work/submit2.txt"
grep -q "nothing submitted" "$work/submit2.txt" || fail "a second submission submitted something"

# 3. Cold cache; cancel one running task; re-submit; only that one runs again.
out="$work/slurm2"
cache="$work/cache_slurm2"
"$iif" sweep "$sweep" --slurm --max-parallel 2 --cpus 1 --out "$out" --cache "$cache" | tee "$work/submit3.txt"
job="$(sed -n 's/^submitted job \([0-9]*\):.*/\1/p' "$work/submit3.txt")"
[ -n "$job" ] || fail "no job id in: $(cat "$work/submit3.txt")"
# Task 1 (fuse.epochs=60, the longest of the first two) once it runs iif: its log has the batch
# script's first line. It starts beside task 0, waits for the nodes they share (the cache lock),
# then trains for a few seconds; the SIGTERM reaches iif in the middle of that.
cancelled=1
task="${job}_$cancelled"
started=""
for _ in $(seq 600); do
  if grep -q "^iif: task $cancelled of job $job" "$out/logs/$cancelled-$job.out" 2>/dev/null; then started=1; break; fi
  sleep 0.1
done
[ -n "$started" ] || fail "task $task never started"
sleep 1
scancel "$task"
say "cancelled task $task (variant $cancelled) while it ran"
for _ in $(seq 300); do
  [ -z "$(squeue -h -j "$job" -o %i 2>/dev/null)" ] && break
  sleep 0.5
done
[ -z "$(squeue -h -j "$job" -o %i 2>/dev/null)" ] || fail "job $job did not end"
set +e
"$iif" sweep "$sweep" --collect --out "$out" | tee "$work/collect3.txt"
rc=${PIPESTATUS[0]}
set -e
[ "$rc" -eq 1 ] || fail "collect after a cancelled task exited $rc, expected 1"
grep -q "^\[$cancelled\] .* cancelled " "$work/collect3.txt" || fail "the collect step did not name variant $cancelled as cancelled"
# iif got the SIGTERM and ended the run cleanly: the task wrote a cancelled result.
grep -q '"status": "cancelled"' "$out/tasks/$cancelled/results.json" || fail "task $cancelled wrote no cancelled result"
"$iif" sweep "$sweep" --slurm --max-parallel 2 --cpus 1 --out "$out" --cache "$cache" --wait | tee "$work/submit4.txt"
grep -q "^submitted job [0-9]*: 1 variant(s) as array $cancelled%2 (3 already have a result)" "$work/submit4.txt" ||
  fail "the re-submission was not exactly variant $cancelled"
/usr/bin/env python3 "$here/compare_sweeps.py" "$work/local" "$out"
left="$(find "$cache" -name '*.lock' -o -name '*.tmp.*' | head -n 5)"
[ -z "$left" ] || fail "left in the cache: $left"
say "cancel + re-submit ran only variant $cancelled; table equals the local one"

# 4. A scene batch, locally and on the cluster.
"$iif" batch "$src/graphs/fusion.json" "$work/scene" "$work/scene_b" --set fuse.epochs=1 --set fuse.levels=8 \
  --set fuse.log2_table=14 --set fuse.batch=4096 --set candidates.K=2 --out "$work/batch_local" \
  --cache "$work/cache_local" --threads 1 >/dev/null
"$iif" batch "$src/graphs/fusion.json" "$work/scene" "$work/scene_b" --set fuse.epochs=1 --set fuse.levels=8 \
  --set fuse.log2_table=14 --set fuse.batch=4096 --set candidates.K=2 --out "$work/batch_slurm" \
  --cache "$work/cache_slurm" --slurm --cpus 1 --wait >/dev/null
/usr/bin/env python3 "$here/compare_sweeps.py" "$work/batch_local" "$work/batch_slurm"
say "batch of 2 scenes on the cluster equals the local batch"
say "ok"
