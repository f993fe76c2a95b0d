// eval.materials — the material metrics of the evaluation protocol (docs/method.md §11)
// -----------------------------------------------------------------------------------------
// Compares rendered material maps (fusion.render_maps) with the scene's ground truth on every
// view, 8-bit quantised, whole frame (eval/material_metrics.h for the exact definitions), and
// publishes the means over views:
//   albedo_psnr, albedo_ssim, albedo_l2, albedo_scaled_psnr, albedo_gt_affine_psnr,
//   albedo_gt_affine_ssim, roughness_l2, metallic_l2 (+ the remaining psnr/ssim/l2 variants).
// albedo_gt_affine: one 3x4 affine per ground-truth object, fitted over all views' pixels of the
// object (GT object ids from the scene's per-view segmentation, else from `segments`).
// Skips (empty outputs) when the scene has no ground truth.
// Files: compare/<view>.png = input | raw candidate 0 (with `candidates`) | ours | ground truth |
// 4x |ours − GT| (albedo, linear values as stored).
#include "eval/material_metrics.h"
#include "eval/materials_eval.h"
#include "core/image_io.h"
#include "fusion/candidates.h"
#include "fusion/material_maps.h"
#include "fusion/segments.h"
#include "iif/param_binding.h"
#include "iif/registry.h"
#include "scene/scene.h"

#include <tbb/parallel_for.h>

namespace iif {
namespace {

struct MaterialsEvalOptions {
  bool images = true;
};

// Each parameter once (iif/param_binding.h): its default is the field's.
const ParamBinder<MaterialsEvalOptions>& materials_eval_params() {
  static const auto params =
      ParamBinder<MaterialsEvalOptions>().param_bool("images", &MaterialsEvalOptions::images, "write the side-by-side PNGs");
  return params;
}

NodeDef make_materials_eval() {
  NodeSchema s("eval.materials", 2, "albedo/roughness/metallic PSNR, SSIM, L2 (raw, scaled, GT-affine) vs ground truth");
  s.input("scene", "Scene", "ground truth (train/{BaseCol,Roughness,Metallic})")
      .input("maps", "MaterialMaps", "rendered prediction (fusion.render_maps)")
      .optional_input("candidates", "Candidates", "for the raw-candidate panel of the side-by-side images")
      .optional_input("segments", "Segments", "GT object ids where the scene has no per-view segmentation")
      .output("metrics", "Json", "the published metrics")
      .output("files", "FileSet", "compare/<view>.png side-by-side images");
  materials_eval_params().declare(s);
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    auto scene = ctx.require<Scene>("scene");
    auto maps = ctx.require<MaterialMaps>("maps");
    if (!scene->has_truth()) {
      ctx.skip("the scene has no ground-truth materials");
      ctx.output("metrics", std::make_shared<Json>(nlohmann::json::object()));
      ctx.output("files", std::make_shared<FileSet>(std::vector<FileSet::File>{}));
      return;
    }
    if (maps->views.size() != scene->views.size())
      throw NodeError("maps hold " + std::to_string(maps->views.size()) + " views, the scene " +
                      std::to_string(scene->views.size()));
    auto seg = ctx.input_as<Segments>("segments");
    std::vector<ViewMaterials> pred;
    std::vector<ViewTruthMaterials> truth;
    // GT object ids from `segments`, for the views without the scene's own segmentation; one slot
    // per view, sized up front, since truth[v].objects points into it.
    std::vector<std::vector<int32_t>> segment_objects(scene->views.size());
    for (size_t v = 0; v < scene->views.size(); ++v) {
      const View& view = scene->views[v];
      const ViewMaps& map = maps->views[v];
      pred.push_back({&map.albedo, &map.roughness, &map.metallic});
      ViewTruthMaterials t{&view.truth.albedo, &view.truth.roughness, &view.truth.metallic, &view.object_index};
      if (t.albedo->channels != 3 || !t.albedo->same_size(map.albedo))
        throw NodeError("view '" + view.name + "': ground-truth albedo is " + std::to_string(t.albedo->width) + "x" +
                        std::to_string(t.albedo->height) + "x" + std::to_string(t.albedo->channels) +
                        ", the prediction " + std::to_string(map.albedo.width) + "x" +
                        std::to_string(map.albedo.height) + "x3");
      if (!t.roughness->empty() && !t.roughness->same_size(*t.albedo)) t.roughness = nullptr;
      if (!t.metallic->empty() && !t.metallic->same_size(*t.albedo)) t.metallic = nullptr;
      if (t.objects->empty() && seg && v < seg->pixel_segment.size()) {
        std::vector<int32_t>& ids = segment_objects[v];
        ids.assign(seg->pixel_segment[v].size(), -1);
        for (size_t p = 0; p < ids.size(); ++p)
          if (seg->pixel_segment[v][p] >= 0) ids[p] = seg->segments[seg->pixel_segment[v][p]].object;
        t.objects = &ids;
      }
      if (!t.objects->empty() && t.objects->size() != t.albedo->pixels()) t.objects = nullptr;
      truth.push_back(t);
    }
    std::map<std::string, double> m;
    try {
      m = evaluate_materials(pred, truth);
    } catch (const std::invalid_argument& e) {
      throw NodeError(e.what());
    }
    nlohmann::json j = nlohmann::json::object();
    for (const auto& [name, value] : m) {
      ctx.metric(name, value);
      j[name] = value;
    }
    std::vector<FileSet::File> files;
    if (materials_eval_params().fill(ctx).images) {
      auto cands = ctx.input_as<Candidates>("candidates");
      files.resize(scene->views.size());
      tbb::parallel_for(size_t(0), scene->views.size(), [&](size_t v) {
        const View& view = scene->views[v];
        const Image& ours = *pred[v].albedo;
        const Image& gt = *truth[v].albedo;
        std::vector<Image> panels;
        Image input = view.image.same_size(ours) && view.image.channels >= 3 ? view.image : Image(ours.width, ours.height, 3);
        if (!scene->ldr)
          for (float& x : input.data) x = std::clamp(x * view.exposure, 0.0f, 1.0f);
        panels.push_back(input);
        if (cands && v < cands->views.size() && cands->K > 0 && cands->views[v].width == ours.width &&
            cands->views[v].height == ours.height) {
          Image raw(ours.width, ours.height, 3);
          for (int y = 0; y < ours.height; ++y)
            for (int x = 0; x < ours.width; ++x) {
              const uint8_t* p = cands->pixel(v, 0, x, y);
              set_rgb(raw, x, y, {Candidates::decode(p[0]), Candidates::decode(p[1]), Candidates::decode(p[2])});
            }
          panels.push_back(raw);
        }
        panels.push_back(ours);
        panels.push_back(gt);
        Image err(ours.width, ours.height, 3);
        for (int y = 0; y < ours.height; ++y)
          for (int x = 0; x < ours.width; ++x) {
            const Vec3f d = rgb_at(ours, x, y) - rgb_at(gt, x, y);
            set_rgb(err, x, y, Vec3f(std::min(1.0f, 4.0f * (std::fabs(d.x) + std::fabs(d.y) + std::fabs(d.z)) / 3.0f)));
          }
        panels.push_back(err);
        files[v] = {"compare/" + (view.name.empty() ? std::to_string(v) : view.name) + ".png",
                    encode_png(side_by_side(panels))};
      });
    }
    ctx.output("metrics", std::make_shared<Json>(std::move(j)));
    ctx.output("files", std::make_shared<FileSet>(std::move(files)));
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_materials_eval);
}  // namespace iif
