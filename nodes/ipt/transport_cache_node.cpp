// ipt.transport_cache — per-pixel pre-integrated incident light (docs/method.md §7)
// -----------------------------------------------------------------------------------------
// For each training pixel (pixel-centre hit): D (cosine sampling, `diffuse_spp`), and S0/S1 at
// `levels` roughness levels linspace(0.02, 1, levels) (GGX half-vector sampling, `level_spp`
// each), with Li = the emitter's radiance where a sample ray hits an emitter (plus, with
// `materials`, the light that emitter reflects on the side hit: ipt/emitter_reflection.h,
// `reflection_samples` cosine rays per triangle and side, as ipt.lighting models it; v6), the
// SLF value otherwise. Stored in half floats. The parameter fit then renders
// L = kd D + ks S0(r) + S1(r) + Le without tracing rays. v7: with `emitter_part` the cache also
// keeps the part of D, S0, S1 that emitters gave (TransportCache::emitter_data), so that a colour
// gain on the emitters is D + (g - 1) D_emitters without a ray (ipt.parameter_fit's `emitter_tint`).
// v8: the training pixels leave out the views that are exposure brackets (ipt/brackets.h), so
// the parameter fit reads the surfaces from the normal views only.
//
// Skip: with `materials` connected and `skip_diffuse` on, objects whose mean base roughness is
// above `diffuse_roughness` and mean metallic below `diffuse_metallic` get only the roughness-1
// level traced (copied to all levels); the fit then keeps their roughness/metallic fixed.
// Alternation (docs/method.md §7.4, optional): with `path_materials` connected (the fitted field of
// a first ipt.parameter_fit), Li is re-rendered with those materials: a sample ray that hits a
// glossy surface (roughness <= `path_roughness`, 0.6) is path-traced on by BRDF sampling up to
// `path_depth` hits (5), terminating into the SLF at the first rough surface; rough first hits
// and emitters are as in the first pass. The field is baked to per-triangle textures first
// (fusion/baked_materials.h; `texel_budget`), a lookup per hit instead of a field query.
// Denoise (optional): an edge-aware cross-bilateral filter on each view's training grid, guided
// by normal, depth and object id.
//
// Parameters: docs/nodes.md (`iif nodes ipt.transport_cache`); their defaults are written once, in
//   TransportCacheBuildOptions and CacheOptions (ipt/transport_cache_build.h, ipt/transport_cache.h).
// Metrics: pixels, rays, seconds, rays_per_second, diffuse_objects, specular_objects,
//   rays_saved_diffuse_skip, path_rays (extra rays of the alternation's path continuation).
// The cache is built by ipt/transport_cache_build.h (build_transport_cache); this file binds the
// parameters to its options (iif/param_binding.h), bakes path_materials and publishes its result.
#include <chrono>

#include "fusion/baked_materials.h"
#include "iif/param_binding.h"
#include "iif/registry.h"
#include "ipt/node_common.h"
#include "ipt/transport_cache_build.h"

namespace iif::ipt {
namespace {

// The node's parameters: the build's options, the roughness levels as a count and their samples
// as JSON (the node checks the two agree and builds CacheOptions' lists from them; the defaults
// are CacheOptions'), and the atlas that bakes path_materials.
struct TransportCacheNodeOptions : TransportCacheBuildOptions {
  int levels = int(CacheOptions{}.levels.size());      // linspace(0.02, 1, levels)
  nlohmann::json level_spp = CacheOptions{}.level_spp;  // one integer per level
  AtlasOptions atlas;
};

// Each parameter once: its default is the field's (TransportCacheBuildOptions, CacheOptions, AtlasOptions).
const ParamBinder<TransportCacheNodeOptions>& transport_cache_params() {
  using O = TransportCacheNodeOptions;
  static const auto params =
      ParamBinder<O>()
          .param_int("diffuse_spp", field_path(&O::sampling, &CacheOptions::diffuse_spp), 1, 1 << 20, "cosine samples for D")
          .param_json("level_spp", &O::level_spp, "GGX samples per roughness level (one integer per level)")
          .param_int("levels", &O::levels, 2, 64, "roughness levels linspace(0.02, 1, levels)")
          .param_int("max_pixels", &O::max_pixels, 0, 1LL << 40, "training pixels at most (a regular grid); 0 = all")
          .param_int("pixel_stride", &O::pixel_stride, 1, 1024, "training-pixel grid stride (at least)")
          .param_int("reflection_samples", &O::reflection_samples, 0, 1 << 20,
                     "with materials: cosine rays per emitter triangle and side estimating the light emitters reflect (as ipt.lighting); 0 = Le only")
          .param_bool("skip_diffuse", &O::skip_diffuse, "trace only the roughness-1 level for objects diffuse in the field")
          .param_float("diffuse_roughness", &O::diffuse_roughness, 0, 1, "an object is diffuse above this mean roughness ...")
          .param_float("diffuse_metallic", &O::diffuse_metallic, 0, 1, "... and below this mean metallic")
          .param_bool("denoise", &O::denoise, "edge-aware filter guided by normal, depth and object id")
          .param_bool("emitter_part", &O::emitter_part,
                      "also keep the part of D, S0, S1 that emitters gave (twice the memory; ipt.parameter_fit's emitter_tint needs it)")
          .param_int("denoise_radius", &O::denoise_radius, 1, 8, "filter radius in training-grid cells")
          .param_int("path_depth", &O::path_depth, 1, 64, "alternation: hits along Li's path at most (1 = SLF at the first hit)")
          .param_float("path_roughness", &O::path_roughness, 0, 1, "alternation: paths terminate into the SLF above this roughness")
          .param_int("texel_budget", field_path(&O::atlas, &AtlasOptions::texel_budget), 1024, int64_t(1) << 28,
                     "alternation: texels of the baked path_materials");
  return params;
}

NodeDef make_transport_cache_node() {
  NodeSchema s("ipt.transport_cache", 8, "per-pixel diffuse and specular incident light pre-integrated (half floats)");
  s.input("scene", "Scene")
      .input("gbuffers", "GBuffers", "pixel-centre hits (render.gbuffer, spp 1)")
      .input("slf", "SurfaceLightField", "indirect light")
      .input("emitters", "EmitterSet", "solved emission")
      .optional_input("materials", "MaterialField", "base field: finds objects that need no specular levels")
      .optional_input("path_materials", "MaterialField",
                      "alternation: fitted materials; Li is path-traced with them through glossy surfaces")
      .output("cache", "TransportCache");
  transport_cache_params().declare(s);
  add_pass_param(s);
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    auto t0 = std::chrono::steady_clock::now();
    auto scene = ctx.require<Scene>("scene");
    if (skip_camera_response_pass(ctx, *scene)) {
      ctx.output("cache", std::make_shared<TransportCache>());
      return;
    }
    auto g = ctx.require<GBuffers>("gbuffers");
    auto slf = ctx.require<SurfaceLightField>("slf");
    auto emitters = ctx.require<EmitterSet>("emitters");
    auto field = ctx.input_as<MaterialField>("materials");
    check_gbuffers(*scene, *g, ctx);

    TransportCacheNodeOptions o = transport_cache_params().fill(ctx);
    CacheOptions& sampling = o.sampling;
    sampling.seed = ctx.seed();
    const int L = o.levels;
    const nlohmann::json& spp_json = o.level_spp;
    if (!spp_json.is_array() || int(spp_json.size()) != L)
      throw NodeError("parameter level_spp: expected an array of " + std::to_string(L) + " integers (one per level)");
    sampling.levels.clear();
    sampling.level_spp.clear();
    for (int l = 0; l < L; ++l) {
      sampling.levels.push_back(0.02f + (1.0f - 0.02f) * float(l) / float(L - 1));
      if (!spp_json[l].is_number_integer() || spp_json[l].get<int64_t>() < 0)
        throw NodeError("parameter level_spp[" + std::to_string(l) + "]: expected an integer >= 0");
      sampling.level_spp.push_back(int(spp_json[l].get<int64_t>()));
    }
    o.progress = [&ctx](double f, const std::string& m) { ctx.progress(f, m); };
    o.check_cancelled = [&ctx] { ctx.check_cancelled(); };

    // The alternation's fitted field, baked to per-triangle textures: a lookup per path hit.
    auto path_field = ctx.input_as<MaterialField>("path_materials");
    std::unique_ptr<BakedMaterials> baked;
    if (path_field) {
      ctx.progress(0.02, "baking path_materials");
      baked = std::make_unique<BakedMaterials>(scene->mesh, *path_field, o.atlas);
    }
    TransportCacheBuild built = build_transport_cache(*scene, *g, *slf, *emitters, field.get(), baked.get(), o);
    for (const auto& m : built.log) ctx.info(m);
    for (const auto& [name, value] : built.metrics) ctx.metric(name, value);
    ctx.metric("seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    ctx.output("cache", std::move(built.cache));
  };
  return def;
}

}  // namespace
IIF_REGISTER_TYPE(TransportCache);
IIF_REGISTER_NODE(make_transport_cache_node);
}  // namespace iif::ipt
