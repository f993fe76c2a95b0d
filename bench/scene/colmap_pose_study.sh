#!/usr/bin/env bash
# The COLMAP pose study (docs/results.md, "Poses from COLMAP"): render a synthetic room, run the
# real COLMAP on its LDR images (CPU SIFT: feature_extractor, exhaustive_matcher, mapper, then
# model_aligner to the known camera centres), run graphs/iif.json on the COLMAP folder with
# COLMAP's poses and on the same folder with the exact poses, and print the pose error and both
# runs' metrics.
#
#   bench/scene/colmap_pose_study.sh OUT [BUILD] [-- prepare options, e.g. --views 48 --width 320 --height 240]
#   IIF_SETS (default "--set-file graphs/sets/demo.json") and IIF_OUTPUTS (default the fused and
#   final material metrics; add "--output render_metrics" for the re-render metrics, which cost
#   more than the rest) go to both pipeline runs. The measurement in docs/results.md:
#   bench/scene/colmap_pose_study.sh /tmp/cps build -- --views 36 --width 256 --height 192 --spp 48 --gt-spp 16 --clamp 20
set -euo pipefail
OUT=${1:?usage: colmap_pose_study.sh OUT [BUILD] [-- prepare options]}
BUILD=${2:-build}
shift $(( $# >= 2 ? 2 : 1 ))
[[ ${1:-} == "--" ]] && shift
STUDY=$BUILD/bench/colmap_pose_study
IIF=$BUILD/bin/iif
mkdir -p "$OUT"
t0=$(date +%s)
"$STUDY" prepare "$OUT" "$@"
t1=$(date +%s)

"$(dirname "$0")/colmap_sfm.sh" "$OUT/photos" "$OUT/ref_images.txt" "$OUT/sfm"
t2=$(date +%s)

# The COLMAP-pose folder: the exact folder's files with COLMAP's model in sparse/0.
rm -rf "$OUT/colmap_poses"
cp -r "$OUT/exact" "$OUT/colmap_poses"
rm -rf "$OUT/colmap_poses/sparse" && mkdir -p "$OUT/colmap_poses/sparse"
cp -r "$OUT/sfm/aligned" "$OUT/colmap_poses/sparse/0"
"$STUDY" compare "$OUT/exact/sparse/0" "$OUT/colmap_poses/sparse/0" >"$OUT/pose_error.json"

for run in exact colmap_poses; do
  # shellcheck disable=SC2086
  "$IIF" run graphs/iif.json --set scene="$OUT/$run" --no-cache --quiet --threads "$(nproc)" \
    ${IIF_OUTPUTS:---output metrics --output fused_metrics} ${IIF_SETS:---set-file graphs/sets/demo.json} \
    --out "$OUT/run_$run" --report "$OUT/run_$run.report.json" >"$OUT/run_$run.log" 2>&1 || { echo "run $run failed: $OUT/run_$run.log"; exit 1; }
done
t3=$(date +%s)
/usr/bin/python3 - "$OUT" <<'PY'
import json, sys
out = sys.argv[1]
pe = json.load(open(f"{out}/pose_error.json"))
print(f"registered {pe['images_registered']}/{pe['images_exact']} images, {pe['points']} points")
print("rotation deg   mean %.4f median %.4f max %.4f" % tuple(pe['rotation_deg'][k] for k in ('mean', 'median', 'max')))
print("translation cm mean %.3f median %.3f max %.3f" % tuple(pe['translation_cm'][k] for k in ('mean', 'median', 'max')))
print("camera", pe['cameras'], "exact", pe['exact_camera'])
rows = {}
for run in ("exact", "colmap_poses"):
    for name in ("fused_metrics", "metrics", "render_metrics"):
        try:
            m = json.load(open(f"{out}/run_{run}/{name}.json"))
        except FileNotFoundError:
            continue
        for k, v in m.items():
            if isinstance(v, (int, float)):
                rows.setdefault(f"{name}.{k}", {})[run] = v
print(f"{'metric':48s} {'exact':>10s} {'colmap':>10s} {'diff':>8s}")
for k, r in sorted(rows.items()):
    a, b = r.get("exact"), r.get("colmap_poses")
    d = "" if a is None or b is None else f"{b - a:+8.3f}"
    print(f"{k:48s} {a if a is None else round(a, 4)!s:>10s} {b if b is None else round(b, 4)!s:>10s} {d}")
PY
echo "times: render+export $((t1 - t0)) s, colmap $((t2 - t1)) s, two pipeline runs $((t3 - t2)) s"
