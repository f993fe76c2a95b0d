// scene.load_fipt — a scene in the FIPT / IRIS / IIF layout (docs/method.md §1.3)
// -----------------------------------------------------------------------------------------
// Reads <path>/scene.obj, <path>/train/transforms.json, the input images train/Image/
// {i:03d}_0001.exr (HDR) or .png (LDR, with Image/cam/exposure.npy), and when present the
// per-view object ids (train/IndexMA), the ground truth (BaseCol, Roughness, Metallic, Emit)
// and the ground-truth response (Image/cam/crf.npy). Cameras are converted into the OpenCV
// convention (docs/file-formats.md). Every bad input stops the node with an error naming the
// file; degenerate triangles are dropped with a warning. Without IndexMA the views carry no
// per-pixel object ids and later stages take them from the G-buffer (ray casting).
//
// Parameters
//   path          scene folder (required)
//   object_from   "group" (`o`/`g` names, default) or "material" (`usemtl` names)
//   images        "auto" (.exr when present, else .png), "hdr", "ldr"; "hdr" reads
//                 train/ImageHDR/*.exr when Image/ holds only PNGs (scenes that carry both)
//   nan_policy    "refuse" (default) or "sanitize" (NaN/Inf -> 0, counted)
//   max_views     first N views only (0 = all)
//   scale_down    integer downsampling factor of every view (1 = full resolution)
//   load_truth    read ground truth and crf.npy when present (default true)
//   index_offset  IndexMA value v -> object v - index_offset (default 0; negative -> background)
// Metrics: views, objects, triangles, degenerate_triangles_dropped, sanitized_values, files_read.
// Cache: in memory only (re-reading the files is as fast as reading a cache entry); the
// fingerprint hashes path, size and mtime of every file the loader may read.
#include "iif/registry.h"
#include "scene/fipt_loader.h"
#include "scene/load_node_common.h"

namespace iif {
namespace {

NodeDef make_load_fipt_node() {
  NodeSchema s("scene.load_fipt", 1, "a scene in the FIPT/IRIS/IIF folder layout: mesh, posed views, exposures, truth");
  s.output("scene", "Scene", "mesh with object ids, posed views, images, exposures, optional ground truth");
  scene::add_common_load_params(s)
      .param_enum("images", "auto", {"auto", "hdr", "ldr"}, "input images: .exr (HDR) or .png (LDR); auto prefers .exr; hdr falls back to train/ImageHDR/")
      .param_bool("load_truth", true, "read BaseCol/Roughness/Metallic/Emit and crf.npy when present");
  // The FIPT layout's file list does not depend on the options.
  auto inputs = [](const std::filesystem::path& root, const scene::LoadOptions&) { return scene::fipt_input_files(root); };
  return scene::loader_node(std::move(s), &scene::load_fipt, inputs);
}

}  // namespace
IIF_REGISTER_NODE(make_load_fipt_node);
}  // namespace iif
