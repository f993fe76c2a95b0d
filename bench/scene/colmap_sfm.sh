#!/usr/bin/env bash
# Runs the real COLMAP on a folder of photos and aligns the result to known camera centres:
#   bench/scene/colmap_sfm.sh PHOTOS REF_IMAGES OUT
# CPU SIFT (feature_extractor, one SIMPLE_RADIAL camera for all images, as COLMAP picks by
# default), exhaustive_matcher, mapper, then model_aligner to REF_IMAGES ("<name> X Y Z" per
# line). Writes OUT/colmap.db, OUT/mapped/<k>/, OUT/aligned/ (the largest model, aligned) and
# OUT/colmap.log. Exit 1 when the mapper finds no model. (Sequential matching, each image with
# its 8 successors, registered 26 of the 36 orbit views where exhaustive matching registers 34.)
set -euo pipefail
PHOTOS=${1:?usage: colmap_sfm.sh PHOTOS REF_IMAGES OUT}
REF=${2:?usage: colmap_sfm.sh PHOTOS REF_IMAGES OUT}
OUT=${3:?usage: colmap_sfm.sh PHOTOS REF_IMAGES OUT}
command -v colmap >/dev/null || { echo "colmap not found (scripts/install-deps.sh installs it)"; exit 2; }
mkdir -p "$OUT"
LOG=$OUT/colmap.log
DB=$OUT/colmap.db
rm -f "$DB" "$LOG"
colmap feature_extractor --database_path "$DB" --image_path "$PHOTOS" \
  --ImageReader.single_camera 1 --ImageReader.camera_model SIMPLE_RADIAL --SiftExtraction.use_gpu 0 >>"$LOG" 2>&1
colmap exhaustive_matcher --database_path "$DB" --SiftMatching.use_gpu 0 >>"$LOG" 2>&1
rm -rf "$OUT/mapped" && mkdir -p "$OUT/mapped"
# One mapper thread: with all cores the order in which images register depends on thread timing,
# so the same photos gave 36/36 views alone and 16/36 under a loaded ctest -j2 (the seed is fixed).
colmap mapper --database_path "$DB" --image_path "$PHOTOS" --output_path "$OUT/mapped" \
  --Mapper.num_threads 1 >>"$LOG" 2>&1
[[ -d $OUT/mapped/0 ]] || { echo "colmap mapper reconstructed nothing (see $LOG)"; exit 1; }
# COLMAP numbers its models by size, largest first: align model 0 to the true camera centres
# (metres), robustly (a camera more than 5 cm off after alignment does not vote).
rm -rf "$OUT/aligned" && mkdir -p "$OUT/aligned"
colmap model_aligner --input_path "$OUT/mapped/0" --output_path "$OUT/aligned" --ref_images_path "$REF" \
  --ref_is_gps 0 --alignment_type custom --robust_alignment 1 --robust_alignment_max_error 0.05 >>"$LOG" 2>&1
[[ -f $OUT/aligned/images.bin || -f $OUT/aligned/images.txt ]] || { echo "colmap model_aligner wrote no model (see $LOG)"; exit 1; }
