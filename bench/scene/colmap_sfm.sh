#!/usr/bin/env bash
# Runs the real COLMAP on a folder of photos and aligns the result to known camera centres:
#   bench/scene/colmap_sfm.sh PHOTOS REF_IMAGES OUT [CAMERA_PARAMS]
# CPU SIFT (feature_extractor, one SIMPLE_RADIAL camera for all images, as COLMAP picks by
# default), exhaustive_matcher, mapper, then model_aligner to REF_IMAGES ("<name> X Y Z" per
# line). CAMERA_PARAMS, when given, is the SIMPLE_RADIAL camera COLMAP starts from, "f,cx,cy,k"
# (what a photo's EXIF would tell it; it is still refined); without it COLMAP guesses a focal
# length of 1.2 x the image width. Writes OUT/colmap.db, OUT/mapped/<k>/, OUT/aligned/ (the
# largest model, aligned) and OUT/colmap.log. The known centres also pick among the mapper's
# tries (the first that registers 90 % of the photos with aligned centres within 5 cm, median).
# Exit 1 when the mapper finds no model. (Sequential matching, each image with its 8
# successors, registered 26 of the 36 orbit views where exhaustive matching registers 34.)
set -euo pipefail
PHOTOS=${1:?usage: colmap_sfm.sh PHOTOS REF_IMAGES OUT [CAMERA_PARAMS]}
REF=${2:?usage: colmap_sfm.sh PHOTOS REF_IMAGES OUT [CAMERA_PARAMS]}
OUT=${3:?usage: colmap_sfm.sh PHOTOS REF_IMAGES OUT [CAMERA_PARAMS]}
CAMERA_PARAMS=${4:-}
command -v colmap >/dev/null || { echo "colmap not found (scripts/install-deps.sh installs it)"; exit 2; }
mkdir -p "$OUT"
LOG=$OUT/colmap.log
DB=$OUT/colmap.db
rm -f "$DB" "$LOG"
CAMERA=()
[[ -n $CAMERA_PARAMS ]] && CAMERA=(--ImageReader.camera_params "$CAMERA_PARAMS")
colmap feature_extractor --database_path "$DB" --image_path "$PHOTOS" \
  --ImageReader.single_camera 1 --ImageReader.camera_model SIMPLE_RADIAL "${CAMERA[@]}" --SiftExtraction.use_gpu 0 >>"$LOG" 2>&1
colmap exhaustive_matcher --database_path "$DB" --SiftMatching.use_gpu 0 >>"$LOG" 2>&1
# One mapper thread: with all cores the order in which images register depends on thread timing,
# so the same photos gave 36/36 views alone and 16/36 under a loaded ctest -j2 (the seed is fixed).
# The mapper can also settle on a bad initial pair and stop with a partial model (15/36 views and
# a focal length 35 % off, once, on the CI machine), or register nearly all views in a wrong
# shape: map again from another seed (up to 3 tries) until a try is good (below).
registered() { colmap model_analyzer --path "$1" 2>&1 | awk '/Registered images/ {print $NF}'; }
# Aligns MODEL to the known camera centres (metres), robustly (a camera more than 5 cm off after
# alignment does not vote), into OUT_MODEL.
align() {
  rm -rf "$2" && mkdir -p "$2"
  colmap model_aligner --input_path "$1" --output_path "$2" --ref_images_path "$REF" \
    --ref_is_gps 0 --alignment_type custom --robust_alignment 1 --robust_alignment_max_error 0.05 >>"$LOG" 2>&1
}
# Median distance (cm) between MODEL's camera centres, once aligned, and the known ones; 1e9 when
# the alignment fails.
centre_error_cm() {
  local a=$OUT/aligned_try
  align "$1" "$a" && colmap model_converter --input_path "$a" --output_path "$a" --output_type TXT >>"$LOG" 2>&1 ||
    { echo 1e9; return; }
  python3 - "$a/images.txt" "$REF" <<'PY'
import sys
ref = {}
for line in open(sys.argv[2]):
    f = line.split()
    if len(f) == 4:
        ref[f[0]] = [float(v) for v in f[1:]]
lines = [l for l in open(sys.argv[1]) if not l.startswith("#")]
err = []
for l in lines[0::2]:  # an image line, then its 2D points
    f = l.split()
    if len(f) < 10 or f[9] not in ref:
        continue
    w, x, y, z, tx, ty, tz = map(float, f[1:8])
    R = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
         [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
         [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    c = [-(R[0][i] * tx + R[1][i] * ty + R[2][i] * tz) for i in range(3)]  # C = -R^T t
    err.append(sum((c[i] - ref[f[9]][i]) ** 2 for i in range(3)) ** 0.5)
err.sort()
print(f"{100 * err[len(err) // 2]:.2f}" if err else "1e9")
PY
  rm -rf "$a"
}
N_PHOTOS=$(find "$PHOTOS" -maxdepth 1 -type f | wc -l)
# A try is good when it registers 90 % of the photos and its aligned camera centres lie within the
# alignment's 5 cm of the known ones (median): once, under load, the mapper registered 35 of 36
# with a focal length 15 % short and centres 15 cm off. Without a good try, the most complete.
BEST=-1
GOOD=0
for SEED in 0 1 2; do
  rm -rf "$OUT/mapped_try" && mkdir -p "$OUT/mapped_try"
  colmap mapper --database_path "$DB" --image_path "$PHOTOS" --output_path "$OUT/mapped_try" \
    --Mapper.num_threads 1 --random_seed "$SEED" >>"$LOG" 2>&1 || true
  N=$([[ -d $OUT/mapped_try/0 ]] && registered "$OUT/mapped_try/0" || echo 0)
  E=$([[ -d $OUT/mapped_try/0 ]] && centre_error_cm "$OUT/mapped_try/0" || echo 1e9)
  echo "mapper seed $SEED: $N of $N_PHOTOS photos registered, median aligned centre error $E cm" | tee -a "$LOG"
  if (( 10 * ${N:-0} >= 9 * N_PHOTOS )) && awk -v e="$E" 'BEGIN { exit !(e <= 5) }'; then
    GOOD=1; rm -rf "$OUT/mapped" && mv "$OUT/mapped_try" "$OUT/mapped"; break
  fi
  if (( ${N:-0} > BEST )); then BEST=${N:-0}; rm -rf "$OUT/mapped" && mv "$OUT/mapped_try" "$OUT/mapped"; fi
done
rm -rf "$OUT/mapped_try"
[[ -d $OUT/mapped/0 ]] || { echo "colmap mapper reconstructed nothing (see $LOG)"; exit 1; }
(( GOOD )) || echo "no mapper try registered 90 % of the photos within 5 cm of the known centres: kept the most complete" | tee -a "$LOG"
# COLMAP numbers its models by size, largest first: align model 0.
align "$OUT/mapped/0" "$OUT/aligned"
[[ -f $OUT/aligned/images.bin || -f $OUT/aligned/images.txt ]] || { echo "colmap model_aligner wrote no model (see $LOG)"; exit 1; }
