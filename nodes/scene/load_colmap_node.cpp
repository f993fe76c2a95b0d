// scene.load_colmap — a COLMAP reconstruction folder plus a mesh in the model's frame
// -----------------------------------------------------------------------------------------
// Reads the sparse model COLMAP writes (sparse/0/ or sparse/: cameras, images, points3D, each
// .bin or .txt), the images it names from images/ (an HDR .exr of the same stem is taken in
// place of the photo when present), a mesh beside them (scene.obj, mesh.ply or scene.ply), and
// when present ground truth under ground_truth/{BaseCol,Roughness,Metallic,Emit}/<stem>.exr and
// per-view object ids under ground_truth/IndexMA/. COLMAP's world-to-camera poses become our
// camera-to-world OpenCV cameras; PINHOLE and SIMPLE_PINHOLE are taken as they are, SIMPLE_RADIAL,
// RADIAL and OPENCV images are undistorted into the pinhole camera of the same intrinsics; any
// other model is an error naming it. Objects come from the mesh's per-face labels, else from its
// connected components. Errors name the file and the entry (docs/file-formats.md, "COLMAP").
//
// Parameters
//   path               scene folder (required)
//   sparse             model folder relative to path ("" = sparse/0, then sparse)
//   images_dir         image folder relative to path ("" = images)
//   mesh               mesh file relative to path ("" = scene.obj, mesh.ply, scene.ply)
//   face_property      PLY face property with object ids ("" = object_id, label, ... when present)
//   unlabeled_objects  a mesh without labels: "components" (default) or "single" (one object)
//   load_truth         read ground_truth/ when present (default true)
//   object_from, nan_policy, max_views, scale_down, index_offset: as scene.load_fipt
// Metrics: views, objects, triangles, degenerate_triangles_dropped, sanitized_values, files_read.
#include "iif/registry.h"
#include "scene/colmap_loader.h"
#include "scene/load_node_common.h"

namespace iif {
namespace {

NodeDef make_load_colmap_node() {
  NodeSchema s("scene.load_colmap", 2, "a COLMAP folder (sparse model .txt/.bin, images/) and a mesh in its frame");
  s.output("scene", "Scene", "mesh with object ids, posed views, images, optional ground truth");
  scene::add_common_load_params(s);
  scene::add_colmap_load_params(s);
  scene::add_exposure_param(s);
  return scene::loader_node(std::move(s), &scene::load_colmap, &scene::colmap_input_files);
}

}  // namespace
IIF_REGISTER_NODE(make_load_colmap_node);
}  // namespace iif
