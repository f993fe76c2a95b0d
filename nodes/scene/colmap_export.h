// Writes a loaded Scene as the folder scene.load_colmap reads (colmap_loader.h): sparse/0/ with
// one PINHOLE camera per distinct intrinsics and the views' exact poses, images/<view>.exr (HDR)
// or .png (LDR), scene.obj with one `o` group per object, and where the scene has them
// ground_truth/{BaseCol,Roughness,Metallic,Emit,IndexMA}/<view>.exr. What it is for: a COLMAP
// folder with known poses, to test the COLMAP path against the layout a scene was made in, and
// the images + camera centres that a run of the real COLMAP (then model_aligner) starts from.
//
// EXR files are written as half floats (core/image_io.h), as the synthetic generator writes them,
// so a scene read from such files round-trips bit for bit.
// Not kept: the camera response (a COLMAP folder has no place for it), and the exposures of LDR
// views written as PNG. With `exif_jpeg` LDR views are JPEG files (quality 100) whose EXIF
// ExposureTime is the view's exposure, as a camera writes its photos, so the loader recovers the
// exposures relative to their median (scene/exif_exposure.h); the pixels then differ from the
// scene's by JPEG's rounding (a step or two).
#pragma once
#include <filesystem>

#include "scene/colmap_model.h"
#include "scene/scene.h"

namespace iif::scene {

struct ColmapExportOptions {
  bool binary = false;      // sparse model as .bin (else .txt)
  bool truth = true;        // ground_truth/ when the scene has it
  bool object_index = true; // ground_truth/IndexMA when the views carry per-pixel object ids
  bool exif_jpeg = false;    // LDR views as JPEG with their exposure in EXIF (else PNG without)
};

// The sparse model of the scene's views (image ids 1.., name = view name + `image_ext`) and
// up to `max_points` mesh vertices as points3D (evenly strided), so that the loader's alignment
// check has points.
ColmapModel colmap_model_of(const Scene& scene, const std::string& image_ext, size_t max_points = 2000);

// Writes the folder (created; files overwritten). Throws std::runtime_error naming a file that
// cannot be written.
void write_colmap_folder(const Scene& scene, const std::filesystem::path& out, const ColmapExportOptions& options = {});

// OBJ text of a mesh: vertices, then per object `o <name>` and its faces.
std::string mesh_to_obj(const Mesh& mesh);

}  // namespace iif::scene
