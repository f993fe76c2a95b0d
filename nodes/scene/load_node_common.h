// Shared by the scene.load_* node recipes: parameter -> LoadOptions, running a loader with the
// node's progress / cancellation / warnings / metrics, and the recipe of a one-layout loader node.
#pragma once
#include <nlohmann/json.hpp>
#include <string>

#include "iif/node.h"
#include "scene/fipt_loader.h"
#include "scene/load_common.h"

namespace iif::scene {

// Declares the parameters both loaders share.
inline NodeSchema& add_common_load_params(NodeSchema& s) {
  return s.param_string("path", std::nullopt, "scene folder (relative paths resolve against the working directory)")
      .param_enum("object_from", "group", {"group", "material"},
                  "OBJ meshes: object ids from `o`/`g` groups or from `usemtl` materials")
      .param_enum("nan_policy", "refuse", {"refuse", "sanitize"},
                  "NaN/Inf in an EXR: refuse the scene, or replace by 0 with a counted warning")
      .param_int("max_views", 0, 0, 1e6, "load only the first N views (0 = all)")
      .param_int("scale_down", 1, 1, 64, "downsample every per-view image by this integer factor (box filter)")
      .param_int("index_offset", 0, -1e6, 1e6,
                 "object id maps: written value v is mesh object v - index_offset; negative = background");
}

// The parameters scene.load_colmap adds to the common ones. `any_layout`: the descriptions of
// scene.load, where images_dir and mesh also serve the nerfstudio layout.
inline NodeSchema& add_colmap_load_params(NodeSchema& s, bool any_layout = false) {
  return s.param_string("sparse", "", "COLMAP model folder relative to path (empty: sparse/0, then sparse)")
      .param_string("images_dir", "",
                    any_layout ? "colmap: image folder (empty: images); nerfstudio: folder file_path is relative to "
                                 "(empty: beside transforms.json); relative to path"
                               : "image folder relative to path (empty: images)")
      .param_string("mesh", "",
                    any_layout ? "mesh file relative to path (empty: the layout's usual names, docs/file-formats.md)"
                               : "mesh file relative to path (empty: scene.obj, mesh.ply, scene.ply)")
      .param_string("face_property", "", "PLY face property holding object ids (empty: object_id, label, ...)")
      .param_enum("unlabeled_objects", "components", {"components", "single"},
                  "a mesh without per-face labels: objects are its connected components, or one object")
      .param_bool("load_truth", true, "read ground_truth/{BaseCol,Roughness,Metallic,Emit} when present");
}

// The exposures of LDR views whose layout records none (COLMAP; nerfstudio without per-frame
// 'exposure'): from the images' EXIF, or 1 everywhere.
inline NodeSchema& add_exposure_param(NodeSchema& s) {
  return s.param_enum("exposures", "exif", {"exif", "unit"},
                      "LDR views whose layout records no exposure (COLMAP; nerfstudio without 'exposure'): relative "
                      "exposures from the images' EXIF (ExposureTime x ISO / FNumber^2, over the median), or 1");
}

inline LoadOptions options_from_params(const nlohmann::json& p) {
  LoadOptions o;
  o.object_from = p.at("object_from").get<std::string>() == "material" ? ObjectFrom::Material : ObjectFrom::Group;
  o.nan_policy = p.at("nan_policy").get<std::string>() == "sanitize" ? NanPolicy::Sanitize : NanPolicy::Refuse;
  o.max_views = int(p.at("max_views").get<int64_t>());
  o.scale_down = int(p.at("scale_down").get<int64_t>());
  o.index_offset = int(p.at("index_offset").get<int64_t>());
  if (p.contains("load_truth")) o.load_truth = p.at("load_truth").get<bool>();
  if (p.contains("exposures")) o.exif_exposures = p.at("exposures").get<std::string>() == "exif";
  if (p.contains("unlabeled_objects"))
    o.components_when_unlabeled = p.at("unlabeled_objects").get<std::string>() == "components";
  if (p.contains("images")) {
    auto k = p.at("images").get<std::string>();
    o.images = k == "hdr" ? ImageKind::Hdr : k == "ldr" ? ImageKind::Ldr : ImageKind::Auto;
  }
  for (auto [key, field] : {std::pair{"transforms", &LoadOptions::transforms}, std::pair{"mesh", &LoadOptions::mesh},
                            std::pair{"face_property", &LoadOptions::face_property},
                            std::pair{"segmentation", &LoadOptions::segmentation},
                            std::pair{"images_dir", &LoadOptions::images_dir}, std::pair{"sparse", &LoadOptions::sparse}})
    if (p.contains(key)) o.*field = p.at(key).get<std::string>();
  return o;
}

template <class LoadFn>
void run_loader(NodeContext& ctx, LoadFn&& load) {
  const std::filesystem::path root = ctx.param<std::string>("path");
  const LoadOptions opt = options_from_params(ctx.params());
  LoadReport report;
  std::shared_ptr<Scene> scene;
  try {
    scene = load(root, opt, report, [&](double f) {
      ctx.check_cancelled();
      ctx.progress(f, "loading views");
    });
  } catch (const LoadError& e) {
    throw NodeError(e.what());
  } catch (const Cancelled&) {
    throw;
  } catch (const std::exception& e) {
    throw NodeError(root.string() + ": " + e.what());
  }
  for (const auto& w : report.warnings) ctx.warn(w);
  for (const auto& n : report.notes) ctx.info(n);
  ctx.metric("views", double(scene->views.size()));
  ctx.metric("objects", double(scene->mesh.num_objects()));
  ctx.metric("triangles", double(scene->mesh.triangles.size()));
  ctx.metric("degenerate_triangles_dropped", double(report.degenerate_triangles));
  ctx.metric("sanitized_values", double(report.sanitized_values));
  ctx.metric("files_read", double(report.files.size()));
  ctx.output("scene", std::move(scene));
}

// The recipe of a one-layout loader node (scene.load_fipt, _nerfstudio, _colmap): `load` run by
// run_loader; the fingerprint hashes the files `inputs(root, options)` names, so an edited
// file on disk is a new key; memory-cached.
template <class LoadFn, class InputsFn>
NodeDef loader_node(NodeSchema schema, LoadFn load, InputsFn inputs) {
  NodeDef def{std::move(schema), nullptr, nullptr};
  def.run = [load](NodeContext& ctx) { run_loader(ctx, load); };
  def.fingerprint = [inputs](const nlohmann::json& params) {
    const std::filesystem::path root = params.at("path").get<std::string>();
    return fingerprint_files(inputs(root, options_from_params(params)));
  };
  def.cache = CachePolicy::Memory;
  return def;
}

}  // namespace iif::scene
