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
// (relight/baked_materials.h; `texel_budget`), a lookup per hit instead of a field query.
// Denoise (optional): an edge-aware cross-bilateral filter on each view's training grid, guided
// by normal, depth and object id.
//
// Parameters: diffuse_spp (256), level_spp ([64,128,128,128,128,128]), levels (6),
//   reflection_samples (256), max_pixels (65536) / pixel_stride, skip_diffuse (true), diffuse_roughness (0.9),
//   diffuse_metallic (0.05), denoise (true), denoise_radius (2), path_depth (5),
//   path_roughness (0.6), texel_budget (2^21).
// Metrics: pixels, rays, seconds, rays_per_second, diffuse_objects, specular_objects,
//   rays_saved_diffuse_skip, path_rays (extra rays of the alternation's path continuation).
#include <array>
#include <chrono>

#include "iif/registry.h"
#include "ipt/emitter_reflection.h"
#include "ipt/node_common.h"
#include "ipt/shading_points.h"
#include "ipt/transport_cache.h"
#include "relight/baked_materials.h"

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

    CacheOptions o;
    o.seed = ctx.seed();
    o.diffuse_spp = int(ctx.param<int64_t>("diffuse_spp"));
    const int L = int(ctx.param<int64_t>("levels"));
    const auto spp_json = ctx.params().at("level_spp");
    if (!spp_json.is_array() || int(spp_json.size()) != L)
      throw NodeError("parameter level_spp: expected an array of " + std::to_string(L) + " integers (one per level)");
    o.levels.clear();
    o.level_spp.clear();
    for (int l = 0; l < L; ++l) {
      o.levels.push_back(0.02f + (1.0f - 0.02f) * float(l) / float(L - 1));
      if (!spp_json[l].is_number_integer() || spp_json[l].get<int64_t>() < 0)
        throw NodeError("parameter level_spp[" + std::to_string(l) + "]: expected an integer >= 0");
      o.level_spp.push_back(int(spp_json[l].get<int64_t>()));
    }

    auto sel = select_training_pixels(*g, int(ctx.param<int64_t>("pixel_stride")),
                                      size_t(ctx.param<int64_t>("max_pixels")));
    if (sel.stride > 1)
      ctx.info("training pixels: " + std::to_string(sel.pixels.size()) + " of " + std::to_string(sel.valid_hits) +
               " hits (grid stride " + std::to_string(sel.stride) + ")");
    auto pts = make_cache_points(*scene, *g, sel);
    const size_t n_obj = scene->mesh.num_objects();
    std::vector<int32_t> object(pts.size());
    for (size_t i = 0; i < pts.size(); ++i) object[i] = g->views[sel.pixels[i].view].at(sel.pixels[i].x, sel.pixels[i].y).object;

    // Which objects are diffuse in the fused field.
    std::vector<uint8_t> specular(n_obj, 1);
    size_t diffuse_objects = 0, skipped_pixels = 0;
    if (field && ctx.param<bool>("skip_diffuse")) {
      auto mats = query_materials(*g, sel, *field);
      std::vector<double> r(n_obj, 0), m(n_obj, 0), c(n_obj, 0);
      for (size_t i = 0; i < pts.size(); ++i) {
        if (object[i] < 0 || size_t(object[i]) >= n_obj) continue;
        r[object[i]] += mats[i].roughness;
        m[object[i]] += mats[i].metallic;
        c[object[i]] += 1;
      }
      for (size_t ob = 0; ob < n_obj; ++ob)
        if (c[ob] > 0 && r[ob] / c[ob] > ctx.param<double>("diffuse_roughness") &&
            m[ob] / c[ob] < ctx.param<double>("diffuse_metallic")) {
          specular[ob] = 0;
          ++diffuse_objects;
        }
      for (size_t i = 0; i < pts.size(); ++i)
        if (object[i] >= 0 && size_t(object[i]) < n_obj && !specular[object[i]]) {
          pts[i].specular = false;
          ++skipped_pixels;
        }
    }
    uint64_t saved = 0;
    for (int l = 0; l + 1 < L; ++l) saved += uint64_t(o.level_spp[l]) * skipped_pixels;
    if (diffuse_objects)  // a partial skip: reported, the node still ran
      ctx.info("skip: " + std::to_string(diffuse_objects) + " of " + std::to_string(n_obj) +
               " objects are diffuse in the fused field: only their roughness-1 specular level is traced (" +
               std::to_string(saved) + " rays saved)");

    // Without Embree's robust flag: 1.2-1.4x faster traversal; a rare miss exactly on a shared
    // edge costs one Monte-Carlo sample (docs/benchmarks.md).
    RayScene rays(scene->mesh, /*robust=*/false);
    EmitterGeometry em(scene->mesh, emitters->emitters.triangles);
    auto path_field = ctx.input_as<MaterialField>("path_materials");
    std::unique_ptr<BakedMaterials> baked;
    PathContinuation path;
    if (path_field) {
      ctx.progress(0.02, "baking path_materials");
      AtlasOptions atlas;
      atlas.texel_budget = ctx.param<int64_t>("texel_budget");
      baked = std::make_unique<BakedMaterials>(scene->mesh, *path_field, atlas);
      path.materials = baked.get();
      path.max_depth = int(ctx.param<int64_t>("path_depth"));
      path.slf_roughness = float(ctx.param<double>("path_roughness"));
      ctx.info("alternation: Li path-traced with path_materials through surfaces with roughness <= " +
               std::to_string(path.slf_roughness) + ", up to " + std::to_string(path.max_depth) + " hits");
    }
    // What a ray that hits an emitter carries: its Le, plus (with the base field) the light it
    // reflects, on each side (ipt/emitter_reflection.h; the lighting solve's model).
    const int reflection_samples = int(ctx.param<int64_t>("reflection_samples"));
    std::array<std::vector<Vec3f>, 2> outgoing{emitters->emitters.radiance, emitters->emitters.radiance};
    if (field && reflection_samples > 0)
      outgoing = emitter_reflection(rays, em, *slf, *field, reflection_samples, ctx.seed() ^ 0x5bd1e995u)
                     .outgoing_all(emitters->emitters.radiance);
    IncidentLight li(rays, em, outgoing[0], *slf, path, &outgoing[1]);
    ctx.progress(0.05, "integrating " + std::to_string(pts.size()) + " pixels");
    auto t1 = std::chrono::steady_clock::now();
    std::vector<float> values;
    uint64_t path_rays = 0;
    uint64_t nrays = integrate_cache(li, em, emitters->emitters.radiance, pts, o, rays.scene_epsilon(), values, &path_rays);
    double trace_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    ctx.check_cancelled();
    if (ctx.param<bool>("denoise")) {
      std::vector<Vec3f> eyes;
      std::vector<std::pair<int, int>> sizes;
      for (size_t v = 0; v < scene->views.size(); ++v) {
        eyes.push_back(scene->views[v].camera.c2w.translation());
        sizes.emplace_back(g->views[v].width, g->views[v].height);
      }
      denoise_cache(sel.pixels, sel.stride, pts, object, eyes, sizes, L, int(ctx.param<int64_t>("denoise_radius")), values);
    }

    auto cache = std::make_shared<TransportCache>();
    cache->levels = o.levels;
    cache->stride = sel.stride;
    cache->pixels = sel.pixels;
    cache->object = object;
    cache->object_specular = specular;
    cache->rays = nrays;
    const int F = cache_floats(L);
    cache->data.resize(pts.size() * F);
    for (size_t i = 0; i < pts.size(); ++i) {
      cache->prim.push_back(pts[i].prim);
      cache->position.push_back(pts[i].position);
      cache->cos_view.push_back(dot(pts[i].normal, pts[i].wo));
      cache->sees_emitter.push_back(pts[i].prim >= 0 && em.of_prim(uint32_t(pts[i].prim)) >= 0);
      cache->set(i, &values[i * F]);
    }
    ctx.metric("pixels", double(pts.size()));
    ctx.metric("rays", double(nrays));
    if (path_field) ctx.metric("path_rays", double(path_rays));
    ctx.metric("seconds_trace", trace_s);
    ctx.metric("rays_per_second", trace_s > 0 ? double(nrays) / trace_s : 0.0);
    ctx.metric("diffuse_objects", double(diffuse_objects));
    ctx.metric("specular_objects", double(n_obj - diffuse_objects));
    ctx.metric("rays_saved_diffuse_skip", double(saved));
    ctx.metric("seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    ctx.output("cache", cache);
  };
  return def;
}

}  // namespace
IIF_REGISTER_TYPE(TransportCache);
IIF_REGISTER_NODE(make_transport_cache_node);
}  // namespace iif::ipt
