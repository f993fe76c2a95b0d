// ipt.transport_cache — per-pixel pre-integrated incident light (docs/method.md §7)
// -----------------------------------------------------------------------------------------
// For each training pixel (pixel-centre hit): D (cosine sampling, `diffuse_spp`), and S0/S1 at
// `levels` roughness levels linspace(0.02, 1, levels) (GGX half-vector sampling, `level_spp`
// each), with Li = the emitter's radiance where a sample ray hits an emitter (plus, with
// `materials`, the light that emitter reflects on the side hit: ipt/emitter_reflection.h,
// `reflection_samples` cosine rays per triangle and side, as ipt.lighting models it; v6), the
// SLF value otherwise. Stored in half floats. The parameter fit then renders
// L = kd D + ks S0(r) + S1(r) + Le without tracing rays.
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
// Parameters: diffuse_spp (256), level_spp ([64,128,128,128,128,128]), levels (6),
//   reflection_samples (256), max_pixels (65536) / pixel_stride, skip_diffuse (true), diffuse_roughness (0.9),
//   diffuse_metallic (0.05), denoise (true), denoise_radius (2), path_depth (5),
//   path_roughness (0.6), texel_budget (2^21).
// Metrics: pixels, rays, seconds, rays_per_second, diffuse_objects, specular_objects,
//   rays_saved_diffuse_skip, path_rays (extra rays of the alternation's path continuation).
// The cache is built by ipt/transport_cache_build.h (build_transport_cache); this file reads the
// parameters into its options, bakes path_materials and publishes its result.
#include <chrono>

#include "fusion/baked_materials.h"
#include "iif/registry.h"
#include "ipt/node_common.h"
#include "ipt/transport_cache_build.h"

namespace iif::ipt {
namespace {

NodeDef make_transport_cache_node() {
  NodeSchema s("ipt.transport_cache", 6, "per-pixel diffuse and specular incident light pre-integrated (half floats)");
  s.input("scene", "Scene")
      .input("gbuffers", "GBuffers", "pixel-centre hits (render.gbuffer, spp 1)")
      .input("slf", "SurfaceLightField", "indirect light")
      .input("emitters", "EmitterSet", "solved emission")
      .optional_input("materials", "MaterialField", "base field: finds objects that need no specular levels")
      .optional_input("path_materials", "MaterialField",
                      "alternation: fitted materials; Li is path-traced with them through glossy surfaces")
      .output("cache", "TransportCache")
      .param_int("diffuse_spp", 256, 1, 1 << 20, "cosine samples for D")
      .param_json("level_spp", nlohmann::json::array({64, 128, 128, 128, 128, 128}),
                  "GGX samples per roughness level (one integer per level)")
      .param_int("levels", 6, 2, 64, "roughness levels linspace(0.02, 1, levels)")
      .param_int("max_pixels", 65536, 0, 1LL << 40, "training pixels at most (a regular grid); 0 = all")
      .param_int("pixel_stride", 1, 1, 1024, "training-pixel grid stride (at least)")
      .param_int("reflection_samples", 256, 0, 1 << 20,
                 "with materials: cosine rays per emitter triangle and side estimating the light emitters reflect (as ipt.lighting); 0 = Le only")
      .param_bool("skip_diffuse", true, "trace only the roughness-1 level for objects diffuse in the field")
      .param_float("diffuse_roughness", 0.9, 0, 1, "an object is diffuse above this mean roughness ...")
      .param_float("diffuse_metallic", 0.05, 0, 1, "... and below this mean metallic")
      .param_bool("denoise", true, "edge-aware filter guided by normal, depth and object id")
      .param_int("denoise_radius", 2, 1, 8, "filter radius in training-grid cells")
      .param_int("path_depth", 5, 1, 64, "alternation: hits along Li's path at most (1 = SLF at the first hit)")
      .param_float("path_roughness", 0.6, 0, 1, "alternation: paths terminate into the SLF above this roughness")
      .param_int("texel_budget", int64_t(1) << 21, 1024, int64_t(1) << 28,
                 "alternation: texels of the baked path_materials");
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

    TransportCacheBuildOptions o;
    CacheOptions& sampling = o.sampling;
    sampling.seed = ctx.seed();
    sampling.diffuse_spp = int(ctx.param<int64_t>("diffuse_spp"));
    const int L = int(ctx.param<int64_t>("levels"));
    const auto spp_json = ctx.params().at("level_spp");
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
    o.max_pixels = size_t(ctx.param<int64_t>("max_pixels"));
    o.pixel_stride = int(ctx.param<int64_t>("pixel_stride"));
    o.reflection_samples = int(ctx.param<int64_t>("reflection_samples"));
    o.skip_diffuse = ctx.param<bool>("skip_diffuse");
    o.diffuse_roughness = ctx.param<double>("diffuse_roughness");
    o.diffuse_metallic = ctx.param<double>("diffuse_metallic");
    o.denoise = ctx.param<bool>("denoise");
    o.denoise_radius = int(ctx.param<int64_t>("denoise_radius"));
    o.path_depth = int(ctx.param<int64_t>("path_depth"));
    o.path_roughness = float(ctx.param<double>("path_roughness"));
    o.progress = [&ctx](double f, const std::string& m) { ctx.progress(f, m); };
    o.check_cancelled = [&ctx] { ctx.check_cancelled(); };

    // The alternation's fitted field, baked to per-triangle textures: a lookup per path hit.
    auto path_field = ctx.input_as<MaterialField>("path_materials");
    std::unique_ptr<BakedMaterials> baked;
    if (path_field) {
      ctx.progress(0.02, "baking path_materials");
      AtlasOptions atlas;
      atlas.texel_budget = ctx.param<int64_t>("texel_budget");
      baked = std::make_unique<BakedMaterials>(scene->mesh, *path_field, atlas);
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
