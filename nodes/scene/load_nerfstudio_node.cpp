// scene.load_nerfstudio — a scene in the ScanNet++ / nerfstudio layout
// -----------------------------------------------------------------------------------------
// Reads a nerfstudio transforms.json (fl_x, fl_y, cx, cy, w, h, per-frame overrides allowed;
// OpenGL camera-to-world poses, converted with c2w[:3, 1:3] *= -1), the frames' images
// (.png/.jpg LDR or .exr HDR), a PLY (ASCII or binary) or OBJ mesh whose face property
// (object_id, label, ...) gives per-face object ids (none: the whole mesh is object 0), and
// optionally a folder of per-view object id maps. Without maps the views carry no per-pixel
// ids and later stages take them from the G-buffer (ray casting). Errors name the file.
//
// Parameters
//   path           scene folder (required)
//   transforms     transforms.json relative to path ("" = transforms.json, nerfstudio/...,
//                  dslr/nerfstudio/transforms.json, the first that exists)
//   images_dir     folder (relative to path) that file_path is relative to ("" = the
//                  transforms.json folder)
//   mesh           mesh file relative to path ("" = scans/scene.ply, scans/mesh_aligned_0.05.ply,
//                  scene.ply, mesh.ply, scene.obj)
//   face_property  PLY face property with object ids ("" = object_id, label, ... when present)
//   segmentation   folder of <image stem>.png|.exr object id maps ("" = none)
//   object_from, nan_policy, max_views, scale_down, index_offset: as scene.load_fipt
// Metrics: views, objects, triangles, degenerate_triangles_dropped, sanitized_values, files_read.
#include "iif/registry.h"
#include "scene/load_node_common.h"
#include "scene/nerfstudio_loader.h"

namespace iif {
namespace {

NodeDef make_load_nerfstudio_node() {
  NodeSchema s("scene.load_nerfstudio", 2, "a scene in the ScanNet++/nerfstudio layout: transforms.json, images, PLY mesh");
  s.output("scene", "Scene", "mesh with object ids, posed views, images");
  scene::add_common_load_params(s)
      .param_string("transforms", "", "transforms.json relative to path (empty: search the usual places)")
      .param_string("images_dir", "", "folder that frames' file_path is relative to (empty: beside transforms.json)")
      .param_string("mesh", "", "mesh file relative to path (empty: search the usual names)")
      .param_string("face_property", "", "PLY face property holding object ids (empty: object_id, label, ...)")
      .param_string("segmentation", "", "folder of per-view object id maps named <image stem>.png|.exr (empty: none)");
  scene::add_exposure_param(s);
  return scene::loader_node(std::move(s), &scene::load_nerfstudio, &scene::nerfstudio_input_files);
}

}  // namespace
IIF_REGISTER_NODE(make_load_nerfstudio_node);
}  // namespace iif
