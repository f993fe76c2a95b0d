#!/usr/bin/env bash
# The prior difficulty ladder's calibration table (docs/synthetic-data.md, "Difficulty ladder"):
# for each rung of PriorSimOptions::preset, synth_prior_calibration_bench on one made scene
# (re-simulates the candidates from its ground truth; no rendering). Columns: raw candidate 0
# (a), candidate 0 after a per-object affine fit to the truth (b), and the bench's other means.
#
#   bench/synth/prior_ladder.sh SCENE_DIR [BUILD_DIR=build] [name=value ...]
# SCENE_DIR: e.g. the demo scene (`iif scene make --preset demo --out DIR`, or the one `iif demo`
# caches); extra name=value pairs go to every rung (for example seed=1).
set -euo pipefail
scene=${1:?usage: prior_ladder.sh SCENE_DIR [BUILD_DIR] [name=value ...]}
build=${2:-build}
shift $(( $# >= 2 ? 2 : 1 ))
bench="$build/bench/synth_prior_calibration_bench"
[ -x "$bench" ] || { echo "prior_ladder.sh: $bench not built (ninja -C $build synth_prior_calibration_bench)" >&2; exit 1; }
first=1
for rung in easy medium hard; do
  out=$("$bench" "$scene" difficulty="$rung" "$@")
  if [ $first = 1 ]; then
    echo "$out" | sed -n '1p' | sed 's/^|/| rung |/'
    echo "$out" | sed -n '2p' | sed 's/^|/|---|/'
    first=0
  fi
  echo "$out" | sed -n '3p' | sed "s/^|/| $rung |/"
done
