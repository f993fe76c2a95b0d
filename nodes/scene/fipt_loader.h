// Loader for the FIPT / IRIS / IIF scene layout (docs/method.md §1.3), so their published scenes
// load unchanged:
//
//   <root>/scene.obj                          mesh; object ids from `o`/`g` groups or `usemtl`
//   <root>/train/transforms.json              camera_angle_x, frames[i].transform_matrix (c2w)
//   <root>/train/Image/{i:03d}_0001.exr|.png  HDR (linear) or LDR (bytes / 255) input
//   <root>/train/Image/cam/exposure.npy       [N] exposures (LDR; 1 with a warning when absent)
//   <root>/train/Image/cam/crf.npy            [3, 1024] ground-truth CRF (evaluation only)
//   <root>/train/IndexMA/{i:03d}_0001.exr     channel 0: object id per pixel (optional)
//   <root>/train/IndexMA/object_ids.txt       per view, the sorted ids it contains (optional)
//   <root>/train/{BaseCol,Roughness,Metallic,Emit}/{i:03d}_0001.exr   ground truth (optional)
//
// Camera: f = 0.5 W / tan(0.5 camera_angle_x) on both axes, cx = W/2, cy = H/2; the file's
// camera looks along +z with x left and y up, ours is OpenCV, so c2w = c2w_file diag(-1,-1,1,1).
// IndexMA values v map to mesh object v - index_offset (negative: background, -1). The
// synthetic generator writes the mesh object index itself (offset 0, background -1). Without
// IndexMA, View::object_index stays empty and the G-buffer's ray-cast object ids are used.
#pragma once
#include <filesystem>
#include <functional>
#include <memory>

#include "scene/load_common.h"
#include "scene/scene.h"

namespace iif::scene {

std::shared_ptr<Scene> load_fipt(const std::filesystem::path& root, const LoadOptions& options, LoadReport& report,
                                 const ProgressFn& progress = {});

// Every file load_fipt may read (for the node's fingerprint); cheap, never throws.
std::vector<std::filesystem::path> fipt_input_files(const std::filesystem::path& root);

// "{i:03d}_0001", the view name of frame i.
std::string fipt_view_name(size_t i);

}  // namespace iif::scene
