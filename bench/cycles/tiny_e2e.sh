#!/usr/bin/env bash
# End to end on the tiny Cycles room: build it (or reuse the cache), then run a graph on it.
#   bench/cycles/tiny_e2e.sh IIF [GRAPH] [extra `iif run` arguments...]
# GRAPH defaults to graphs/iif.json; the run's --out, --cache and --report go to a fresh temporary
# folder (printed). Exit 77 when blender is missing (ctest SKIP_RETURN_CODE), else the run's status,
# or 1 when its evaluation metrics are missing or not finite.
# ctest cycles_tiny_e2e (bench/cycles/CMakeLists.txt) runs it in CI.
set -uo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
iif="${1:?usage: tiny_e2e.sh IIF [GRAPH] [iif run arguments...]}"
graph="${2:-$here/../../graphs/iif.json}"
shift $(( $# >= 2 ? 2 : 1 ))
scene="$(/usr/bin/python3 "$here/family.py" build tiny --iif "$iif" | tail -n 1)"
rc=${PIPESTATUS[0]}
[ "$rc" -eq 0 ] || exit "$rc"
work="$(mktemp -d "${TMPDIR:-/tmp}/iif-cycles-tiny-e2e.XXXXXX")"
echo "tiny_e2e: scene $scene, run folder $work" >&2
"$iif" run "$graph" --set scene="$scene" --out "$work/out" --cache "$work/cache" --report "$work/report.json" "$@"
rc=$?
[ "$rc" -eq 0 ] || exit "$rc"
# The run succeeded; its metrics must be numbers (a NaN or a missing evaluation is a failure).
exec /usr/bin/python3 - "$work/report.json" <<'PY'
import json, math, sys
rep = json.load(open(sys.argv[1]))
m = rep["metrics"]
need = ["eval.albedo_psnr", "eval.roughness_l2", "render_eval.rgb_ldr_psnr"]
bad = [k for k in need if not isinstance(m.get(k), (int, float)) or not math.isfinite(m[k])]
if bad:
    sys.exit("tiny_e2e: metrics missing or not finite: " + ", ".join(bad))
print("tiny_e2e: " + ", ".join("%s %.4g" % (k, m[k]) for k in need))
PY
