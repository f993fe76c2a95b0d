#!/usr/bin/env bash
# End to end on the tiny Cycles room: build it (or reuse the cache), then run a graph on it.
#   bench/cycles/tiny_e2e.sh IIF [GRAPH] [extra `iif run` arguments...]
# GRAPH defaults to graphs/iif.json; the run's --out, --cache and --report go to a fresh temporary
# folder (printed). Exit 77 when blender is missing (ctest SKIP_RETURN_CODE), else the run's status.
# One line in a CMakeLists.txt makes it a test:
#   add_test(NAME cycles_tiny_e2e COMMAND ${CMAKE_SOURCE_DIR}/bench/cycles/tiny_e2e.sh $<TARGET_FILE:iif>)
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
exec "$iif" run "$graph" --set scene="$scene" --out "$work/out" --cache "$work/cache" --report "$work/report.json" "$@"
