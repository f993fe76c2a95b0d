// render.gbuffer — first-hit G-buffers of every view
// -----------------------------------------------------------------------------------------
// Casts one ray through each pixel centre (spp = 1, jitter = false) or `spp` uniformly
// jittered sub-pixel rays per pixel into the scene mesh (Embree 3) and records, per sample, the
// hit position, the shading normal (geometric normal turned towards the camera), the triangle
// and its object id (Mesh::object_id); misses have triangle -1. Sub-pixel positions come from
// a PCG32 stream per pixel seeded by (node seed, view index, pixel), so the result does not
// depend on the thread count.
//
// Parameters
//   spp     samples per pixel (default 1)
//   jitter  jittered sub-pixel positions even with spp = 1 (default false)
// Metrics: hit_fraction (share of samples that hit the mesh).
#include "core/rng.h"
#include "iif/param_binding.h"
#include "iif/registry.h"
#include "render/gbuffer.h"

namespace iif {
namespace {

struct GBufferNodeOptions {
  int spp = 1;
  bool jitter = false;
};

// Each parameter once (iif/param_binding.h): its default is the field's.
const ParamBinder<GBufferNodeOptions>& gbuffer_params() {
  using O = GBufferNodeOptions;
  static const auto params = ParamBinder<O>()
                                 .param_int("spp", &O::spp, 1, 256, "rays per pixel")
                                 .param_bool("jitter", &O::jitter, "jittered sub-pixel positions (always on when spp > 1)");
  return params;
}

NodeDef make_gbuffer_node() {
  NodeSchema s("render.gbuffer", 1, "per-view first-hit position, shading normal, triangle and object id (Embree 3)");
  s.input("scene", "Scene", "mesh and posed views")
      .output("gbuffers", "GBuffers", "one G-buffer per view, in the scene's view order");
  gbuffer_params().declare(s);
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    auto scene = ctx.require<Scene>("scene");
    const GBufferNodeOptions o = gbuffer_params().fill(ctx);
    if (scene->mesh.triangles.empty()) throw NodeError("the scene mesh has no triangles: nothing to ray cast");
    auto out = std::make_shared<GBuffers>();
    std::unique_ptr<RayScene> rays;
    try {
      rays = std::make_unique<RayScene>(scene->mesh);
    } catch (const std::exception& e) {
      throw NodeError(std::string("cannot build the ray-casting scene: ") + e.what());
    }
    size_t hits = 0, total = 0;
    for (size_t v = 0; v < scene->views.size(); ++v) {
      ctx.check_cancelled();
      const Camera& cam = scene->views[v].camera;
      if (cam.width <= 0 || cam.height <= 0 || !(cam.fx > 0) || !(cam.fy > 0))
        throw NodeError("view " + scene->views[v].name + ": camera has no pixels or a non-positive focal length");
      out->views.push_back(render_gbuffer(*rays, cam, o.spp, o.jitter, mix_seed(ctx.seed(), v)));
      for (const auto& g : out->views.back().samples) hits += g.valid();
      total += out->views.back().samples.size();
      ctx.progress(double(v + 1) / double(scene->views.size()), "view " + scene->views[v].name);
    }
    ctx.metric("hit_fraction", total ? double(hits) / double(total) : 0.0);
    ctx.output("gbuffers", out);
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_gbuffer_node);
}  // namespace iif
