// Loader for the folder COLMAP itself leaves behind, plus a mesh in the model's frame:
//
//   <root>/sparse/0/ or <root>/sparse/   cameras, images, points3D as .bin or .txt (param sparse)
//   <root>/images/<NAME>                 the images the model names (param images_dir); where
//                                        NAME itself is absent, the same stem with .exr, .hdr,
//                                        .png, .jpg or .jpeg (HDR merges of the photos COLMAP saw)
//   <root>/scene.obj | mesh.ply | scene.ply   the mesh, in the model's frame (param mesh)
//   <root>/ground_truth/{BaseCol,Roughness,Metallic,Emit}/<image stem>.exr   optional truth
//   <root>/ground_truth/IndexMA/<image stem>.exr   optional per-view object ids (as FIPT)
//
// Views are the model's images in order of name (image ids are arbitrary); view name = the
// image's file stem, so candidates are <stem>_{k:03d}.png. Poses: COLMAP stores
// world-to-camera (q, t) for a camera with x right, y down, z forward — ours — so
// c2w = [R(q)ᵀ | −R(q)ᵀ t]. Cameras: see colmap_camera.h (distorted models are undistorted).
// Objects: per-face labels of the mesh (PLY face property, OBJ groups/materials); without any,
// the mesh's connected components (mesh_components.h), or one object (unlabeled = single).
// Checks beyond the per-file ones: every model image exists on disk and is the camera's size;
// images on disk that the model lacks (COLMAP did not register them) are skipped with a warning;
// the mesh must be near the cameras (some camera centre within one bounding-box diagonal of
// the mesh's box), else it is not in the model's frame; a sparse model whose points mostly lie
// off the mesh's box is a warning (model_aligner not run?).
#pragma once
#include <filesystem>
#include <memory>

#include "scene/load_common.h"

namespace iif::scene {

std::shared_ptr<Scene> load_colmap(const std::filesystem::path& root, const LoadOptions& options, LoadReport& report,
                                   const ProgressFn& progress = {});

// The model folder and mesh the options select; empty when none exists.
std::filesystem::path colmap_model_dir(const std::filesystem::path& root, const LoadOptions& options);
std::filesystem::path colmap_mesh_path(const std::filesystem::path& root, const LoadOptions& options);

// Every file load_colmap may read (for the node's fingerprint); never throws.
std::vector<std::filesystem::path> colmap_input_files(const std::filesystem::path& root, const LoadOptions& options);

}  // namespace iif::scene
