#!/usr/bin/env bash
# Runs the real COLMAP on a folder of photos and aligns the result to known camera centres:
#   bench/scene/colmap_sfm.sh PHOTOS REF_IMAGES OUT [CAMERA_PARAMS]
# CPU SIFT (feature_extractor, one SIMPLE_RADIAL camera for all images, as COLMAP picks by
# default), exhaustive_matcher, mapper, then model_aligner to REF_IMAGES ("<name> X Y Z" per
# line). CAMERA_PARAMS, when given, is the SIMPLE_RADIAL camera COLMAP starts from, "f,cx,cy,k"
# (what a photo's EXIF would tell it; it is still refined); without it COLMAP guesses a focal
# length of 1.2 x the image width. Writes OUT/colmap.db, OUT/mapped/<k>/, OUT/aligned/ (the
# largest model, aligned) and OUT/colmap.log. Exit 1 when the mapper finds no model. (Sequential matching, each image with its 8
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
# a focal length 35 % off, once, on the CI machine): while the largest model has fewer than 90 %
# of the photos, map again from another seed (up to 3 tries) and keep the most complete run.
registered() { colmap model_analyzer --path "$1" 2>&1 | awk '/Registered images/ {print $NF}'; }
N_PHOTOS=$(find "$PHOTOS" -maxdepth 1 -type f | wc -l)
BEST=-1
for SEED in 0 1 2; do
  rm -rf "$OUT/mapped_try" && mkdir -p "$OUT/mapped_try"
  colmap mapper --database_path "$DB" --image_path "$PHOTOS" --output_path "$OUT/mapped_try" \
    --Mapper.num_threads 1 --random_seed "$SEED" >>"$LOG" 2>&1 || true
  N=$([[ -d $OUT/mapped_try/0 ]] && registered "$OUT/mapped_try/0" || echo 0)
  echo "mapper seed $SEED: $N of $N_PHOTOS photos registered" | tee -a "$LOG"
  if (( ${N:-0} > BEST )); then BEST=${N:-0}; rm -rf "$OUT/mapped" && mv "$OUT/mapped_try" "$OUT/mapped"; fi
  (( 10 * BEST >= 9 * N_PHOTOS )) && break
done
rm -rf "$OUT/mapped_try"
[[ -d $OUT/mapped/0 ]] || { echo "colmap mapper reconstructed nothing (see $LOG)"; exit 1; }
# COLMAP numbers its models by size, largest first: align model 0 to the true camera centres
# (metres), robustly (a camera more than 5 cm off after alignment does not vote).
rm -rf "$OUT/aligned" && mkdir -p "$OUT/aligned"
colmap model_aligner --input_path "$OUT/mapped/0" --output_path "$OUT/aligned" --ref_images_path "$REF" \
  --ref_is_gps 0 --alignment_type custom --robust_alignment 1 --robust_alignment_max_error 0.05 >>"$LOG" 2>&1
[[ -f $OUT/aligned/images.bin || -f $OUT/aligned/images.txt ]] || { echo "colmap model_aligner wrote no model (see $LOG)"; exit 1; }
