#!/usr/bin/env bash
# Poses that are not exact, in CI: render a synthetic room along an orbit (36 views, 256x192),
# run the real COLMAP on it (bench/scene/colmap_sfm.sh: CPU SIFT, exhaustive matching, mapper
# started from the camera's focal length, model_aligner to the true camera centres), and check
# that COLMAP registers most views with poses close to the truth and that its folder
# (SIMPLE_RADIAL camera: undistorted on load) loads through scene.load. The pose study (bench/scene/colmap_pose_study.sh, docs/results.md) runs
# the whole pipeline on such poses; this test keeps the path from rendering to loading working.
#   colmap_sfm_test.sh COLMAP_POSE_STUDY_BINARY WORK_DIR      exit 77 (skipped) without colmap
set -euo pipefail
STUDY=${1:?usage: colmap_sfm_test.sh COLMAP_POSE_STUDY_BINARY WORK_DIR}
WORK=${2:?usage: colmap_sfm_test.sh COLMAP_POSE_STUDY_BINARY WORK_DIR}
HERE=$(cd "$(dirname "$0")" && pwd)
command -v colmap >/dev/null || { echo "colmap not installed: skipped (scripts/install-deps.sh installs it)"; exit 77; }
rm -rf "$WORK" && mkdir -p "$WORK"
"$STUDY" prepare "$WORK" --preset demo --views 36 --width 256 --height 192 --spp 4 --gt-spp 16
# COLMAP starts from the rendering camera's focal length, as a photo's EXIF would give it (and
# refines it): from 1.2 x the width it once settled on 15 of 36 views and a focal 35 % short.
# cameras.txt: "ID PINHOLE W H fx fy cx cy" -> SIMPLE_RADIAL "f,cx,cy,k" with no distortion.
START=$(awk '!/^#/ && NF >= 8 {print $5 "," $7 "," $8 ",0"; exit}' "$WORK/exact/sparse/0/cameras.txt")
"$HERE/../../bench/scene/colmap_sfm.sh" "$WORK/photos" "$WORK/ref_images.txt" "$WORK/sfm" "$START"
cp -r "$WORK/exact" "$WORK/colmap_poses"
rm -rf "$WORK/colmap_poses/sparse" && mkdir -p "$WORK/colmap_poses/sparse"
cp -r "$WORK/sfm/aligned" "$WORK/colmap_poses/sparse/0"
"$STUDY" compare "$WORK/exact/sparse/0" "$WORK/colmap_poses/sparse/0" >"$WORK/pose_error.json"
"$STUDY" load "$WORK/colmap_poses" >"$WORK/load.json"
python3 - "$WORK" <<'PY'
import json, sys
work = sys.argv[1]
pe = json.load(open(f"{work}/pose_error.json"))
ld = json.load(open(f"{work}/load.json"))
print(f"registered {pe['images_registered']}/{pe['images_exact']}, rotation deg {pe['rotation_deg']}, "
      f"translation cm {pe['translation_cm']}, camera {pe['cameras'][0]['model']} {pe['cameras'][0]['params']}")
print(f"loaded: layout {ld['layout']}, {ld['views']} views, {ld['objects']} objects")
fails = []
if pe["images_registered"] < 0.8 * pe["images_exact"]:
    fails.append("COLMAP registered fewer than 80% of the views")
# Bounds above COLMAP's run-to-run jitter on this scene (docs/results.md), so they catch a broken
# convention (tens of degrees off) and not the jitter: the median rotation error was 0.93-1.45 deg
# in earlier sessions and 1.0, 1.1, 1.7 and 3.3 deg (35/36 views, max 4.2) in four runs of one
# session (2026-12-24) on the same photos; COLMAP's threaded steps are not deterministic (one
# matching thread did not make them so).
if pe["rotation_deg"]["median"] > 5.0:
    fails.append(f"median rotation error {pe['rotation_deg']['median']:.3f} deg > 5")
if pe["translation_cm"]["median"] > 15.0:
    fails.append(f"median camera-centre error {pe['translation_cm']['median']:.2f} cm > 15")
if ld["layout"] != "colmap" or ld["views"] != pe["images_registered"] or not ld["has_truth"]:
    fails.append("the COLMAP folder did not load as a COLMAP scene with every registered view and its truth")
if not any("undistorted" in w for w in ld["warnings"]) and pe["cameras"][0]["model"] != "PINHOLE":
    fails.append("a distorted COLMAP camera was not undistorted on load")
for f in fails:
    print("FAIL:", f)
sys.exit(1 if fails else 0)
PY
