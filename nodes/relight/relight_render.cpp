#include "relight/relight_render.h"

#include "core/image_io.h"
#include "eval/render_metrics.h"
#include "iif/param_binding.h"
#include "render/ray_scene.h"

namespace iif {

std::vector<size_t> select_views(const nlohmann::json& views, const Scene& scene, std::vector<std::string>* dropped) {
  std::vector<size_t> out;
  if (!views.is_array()) throw NodeError("views: expected an array of view indices");
  for (const auto& v : views) {
    if (!v.is_number_integer() || v.get<int64_t>() < 0) throw NodeError("views: " + v.dump() + " is not a view index");
    // Indices past the scene's views are dropped (one graph serves scenes of several sizes).
    if (v.get<size_t>() >= scene.views.size()) {
      if (dropped) dropped->push_back(v.dump());
      continue;
    }
    out.push_back(v.get<size_t>());
  }
  if (views.empty())
    for (size_t i = 0; i < scene.views.size(); ++i) out.push_back(i);
  if (out.empty()) throw NodeError("views: none of " + views.dump() + " is a view of this scene (it has " +
                                   std::to_string(scene.views.size()) + ")");
  return out;
}

Image frame_of(const Tensor& t, int64_t i) {
  const int H = int(t.shape[1]), W = int(t.shape[2]);
  Image img(W, H, 3);
  std::copy_n(t.data.begin() + i * int64_t(W) * H * 3, size_t(W) * H * 3, img.data.begin());
  return img;
}

std::vector<size_t> selected_views(NodeContext& ctx, const Scene& scene) {
  std::vector<std::string> dropped;
  auto v = select_views(ctx.params().at("views"), scene, &dropped);
  for (const auto& d : dropped) ctx.warn("view " + d + " is past the scene's last view: dropped");
  return v;
}

RelightFrames render_relit(const Scene& scene, const std::vector<size_t>& views, const MaterialSource& materials,
                           const Emitters& emitters, const std::vector<EmitterEdit>& edits,
                           const PathTracerOptions& options, const std::string& prefix, NodeContext* ctx) {
  EditedLighting lit = apply_emitter_edits(scene.mesh, emitters, edits);
  RayScene rays(lit.mesh);
  PathTracer pt(rays, materials, lit.emitters);
  RelightFrames f;
  int W = views.empty() ? 0 : scene.views[views[0]].camera.width;
  int H = views.empty() ? 0 : scene.views[views[0]].camera.height;
  std::vector<float> data;
  data.reserve(views.size() * size_t(W) * H * 3);
  for (size_t k = 0; k < views.size(); ++k) {
    const View& view = scene.views[views[k]];
    if (ctx) {
      ctx->check_cancelled();
      ctx->progress(double(k) / double(views.size()), "relighting " + view.name);
    }
    if (view.camera.width != W || view.camera.height != H) throw NodeError("relight: views differ in resolution");
    Image img = pt.render(view.camera, options, int(views[k]));
    data.insert(data.end(), img.data.begin(), img.data.end());
    f.files.push_back({prefix + "/" + view.name + ".exr", encode_exr(img)});
    f.files.push_back({prefix + "/" + view.name + ".png", encode_png(hdr_for_comparison(img, view.exposure))});
  }
  f.images = std::make_shared<Tensor>(std::vector<int64_t>{int64_t(views.size()), H, W, 3}, std::move(data));
  return f;
}

namespace {

// The parameters every relight node shares. edits and views are read where they are used
// (parse_emitter_edits, selected_views); the path tracer's options are the tracer's, with more
// bounces by default (16; PathTracerOptions' is 5).
struct RelightOptions {
  nlohmann::json edits = nlohmann::json::array();
  nlohmann::json views = nlohmann::json::array({0});
  PathTracerOptions trace = [] {
    PathTracerOptions o;
    o.max_depth = 16;
    return o;
  }();
};

// Each parameter once (iif/param_binding.h): its default is the field's.
const ParamBinder<RelightOptions>& relight_binder() {
  using O = RelightOptions;
  static const auto params =
      ParamBinder<O>()
          .param_json("edits", &O::edits, "emitter edits (relight/emitter_edit.h, docs/export.md)")
          .param_json("views", &O::views, "training-view indices whose cameras render; [] = all")
          .param_int("spp", field_path(&O::trace, &PathTracerOptions::spp), 1, 1 << 16, "samples per pixel")
          .param_int("max_depth", field_path(&O::trace, &PathTracerOptions::max_depth), 1, 64,
                     "bounces (Russian roulette from 3)");
  return params;
}

}  // namespace

NodeSchema& relight_params(NodeSchema& s) { return relight_binder().declare(s); }

PathTracerOptions relight_options(const NodeContext& ctx) {
  PathTracerOptions o = relight_binder().fill(ctx).trace;
  o.seed = ctx.seed();
  return o;
}

}  // namespace iif
