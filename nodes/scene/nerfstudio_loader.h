// Loader for the ScanNet++ / nerfstudio layout (docs/method.md §1.3, "real-data layout"):
//
//   <root>/<transforms>    nerfstudio transforms.json: fl_x, fl_y, cx, cy, w, h at the top level
//                          (each may be overridden per frame), frames[i].file_path and
//                          frames[i].transform_matrix (OpenGL c2w: x right, y up, z backward)
//   images                 file_path relative to the transforms.json folder, or to
//                          <root>/<images_dir> when that option is set (ScanNet++ keeps
//                          dslr/nerfstudio/transforms.json beside dslr/resized_undistorted_images/)
//   <root>/<mesh>          PLY (ASCII or binary) or OBJ; a face property such as object_id or
//                          label gives per-face object ids, otherwise the whole mesh is object 0
//   <root>/<segmentation>  optional folder of per-view object id maps named <image stem>.png|.exr
//
// Poses are converted with c2w[:3, 1:3] *= -1 into our OpenCV camera. .png/.jpg images are
// LDR (bytes / 255, exposure from a per-frame "exposure" key or 1); .exr images are HDR.
// Frames with "is_bad": true (ScanNet++) are skipped with a warning. Distortion coefficients
// (k1.., p1..) are not applied: the images must be undistorted (a warning says so when non-zero).
#pragma once
#include <filesystem>
#include <memory>

#include "scene/fipt_loader.h"
#include "scene/load_common.h"

namespace iif::scene {

std::shared_ptr<Scene> load_nerfstudio(const std::filesystem::path& root, const LoadOptions& options,
                                       LoadReport& report, const ProgressFn& progress = {});

// The transforms.json and mesh files the options select (first existing candidate); empty
// path when none exists.
std::filesystem::path nerfstudio_transforms_path(const std::filesystem::path& root, const LoadOptions& options);
std::filesystem::path nerfstudio_mesh_path(const std::filesystem::path& root, const LoadOptions& options);

// Every file load_nerfstudio may read (for the node's fingerprint); never throws.
std::vector<std::filesystem::path> nerfstudio_input_files(const std::filesystem::path& root, const LoadOptions& options);

}  // namespace iif::scene
