#include "ipt/transport_cache_build.h"

#include <array>
#include <chrono>

#include "ipt/brackets.h"
#include "ipt/emitter_reflection.h"
#include "ipt/shading_points.h"

namespace iif::ipt {

TransportCacheBuild build_transport_cache(const Scene& scene, const GBuffers& g, const SurfaceLightField& slf,
                                          const EmitterSet& emitters, const MaterialField* field,
                                          const MaterialSource* path_materials,
                                          const TransportCacheBuildOptions& opt) {
  TransportCacheBuild result;
  const CacheOptions& o = opt.sampling;
  const int L = int(o.levels.size());
  const std::vector<uint8_t> normal = normal_views(scene);  // the fit reads surfaces: no bracket (ipt/brackets.h)
  auto sel = select_training_pixels(g, opt.pixel_stride, opt.max_pixels, &normal);
  if (sel.stride > 1)
    result.log.push_back("training pixels: " + std::to_string(sel.pixels.size()) + " of " + std::to_string(sel.valid_hits) +
                         " hits (grid stride " + std::to_string(sel.stride) + ")");
  auto pts = make_cache_points(scene, g, sel);
  const size_t n_obj = scene.mesh.num_objects();
  std::vector<int32_t> object(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) object[i] = g.views[sel.pixels[i].view].at(sel.pixels[i].x, sel.pixels[i].y).object;

  // Which objects are diffuse in the fused field.
  std::vector<uint8_t> specular(n_obj, 1);
  size_t diffuse_objects = 0, skipped_pixels = 0;
  if (field && opt.skip_diffuse) {
    auto mats = query_materials(g, sel, *field);
    std::vector<double> r(n_obj, 0), m(n_obj, 0), c(n_obj, 0);
    for (size_t i = 0; i < pts.size(); ++i) {
      if (object[i] < 0 || size_t(object[i]) >= n_obj) continue;
      r[object[i]] += mats[i].roughness;
      m[object[i]] += mats[i].metallic;
      c[object[i]] += 1;
    }
    for (size_t ob = 0; ob < n_obj; ++ob)
      if (c[ob] > 0 && r[ob] / c[ob] > opt.diffuse_roughness && m[ob] / c[ob] < opt.diffuse_metallic) {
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
    result.log.push_back("skip: " + std::to_string(diffuse_objects) + " of " + std::to_string(n_obj) +
                         " objects are diffuse in the fused field: only their roughness-1 specular level is traced (" +
                         std::to_string(saved) + " rays saved)");

  // Without Embree's robust flag: 1.2-1.4x faster traversal; a rare miss exactly on a shared
  // edge costs one Monte-Carlo sample (docs/benchmarks.md).
  RayScene rays(scene.mesh, /*robust=*/false);
  EmitterGeometry em(scene.mesh, emitters.emitters.triangles);
  PathContinuation path;
  if (path_materials) {
    path.materials = path_materials;
    path.max_depth = opt.path_depth;
    path.slf_roughness = opt.path_roughness;
    result.log.push_back("alternation: Li path-traced with path_materials through surfaces with roughness <= " +
                         std::to_string(path.slf_roughness) + ", up to " + std::to_string(path.max_depth) + " hits");
  }
  // What a ray that hits an emitter carries: its Le, plus (with the base field) the light it
  // reflects, on each side (ipt/emitter_reflection.h; the lighting solve's model).
  std::array<std::vector<Vec3f>, 2> outgoing{emitters.emitters.radiance, emitters.emitters.radiance};
  if (field && opt.reflection_samples > 0)
    outgoing = emitter_reflection(rays, em, slf, *field, opt.reflection_samples, o.seed ^ 0x5bd1e995u)
                   .outgoing_all(emitters.emitters.radiance);
  IncidentLight li(rays, em, outgoing[0], slf, path, &outgoing[1]);
  if (opt.progress) opt.progress(0.05, "integrating " + std::to_string(pts.size()) + " pixels");
  auto t1 = std::chrono::steady_clock::now();
  std::vector<float> values, from_emitters;
  uint64_t path_rays = 0;
  uint64_t nrays = integrate_cache(li, em, emitters.emitters.radiance, pts, o, rays.scene_epsilon(), values, &path_rays,
                                   opt.emitter_part ? &from_emitters : nullptr);
  double trace_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  if (opt.check_cancelled) opt.check_cancelled();
  if (opt.denoise) {
    std::vector<Vec3f> eyes;
    std::vector<std::pair<int, int>> sizes;
    for (size_t v = 0; v < scene.views.size(); ++v) {
      eyes.push_back(scene.views[v].camera.c2w.translation());
      sizes.emplace_back(g.views[v].width, g.views[v].height);
    }
    denoise_cache(sel.pixels, sel.stride, pts, object, eyes, sizes, L, opt.denoise_radius, values);
    if (opt.emitter_part)
      denoise_cache(sel.pixels, sel.stride, pts, object, eyes, sizes, L, opt.denoise_radius, from_emitters);
  }

  TransportCache& cache = *result.cache;
  cache.levels = o.levels;
  cache.stride = sel.stride;
  cache.pixels = sel.pixels;
  cache.object = object;
  cache.object_specular = specular;
  cache.rays = nrays;
  const int F = cache_floats(L);
  cache.data.resize(pts.size() * F);
  if (opt.emitter_part) cache.emitter_data.resize(pts.size() * F);
  for (size_t i = 0; i < pts.size(); ++i) {
    cache.prim.push_back(pts[i].prim);
    cache.position.push_back(pts[i].position);
    cache.cos_view.push_back(dot(pts[i].normal, pts[i].wo));
    cache.sees_emitter.push_back(pts[i].prim >= 0 && em.of_prim(uint32_t(pts[i].prim)) >= 0);
    cache.set(i, &values[i * F]);
    if (opt.emitter_part) cache.set_emitter_part(i, &from_emitters[i * F]);
  }
  auto& metrics = result.metrics;
  metrics["pixels"] = double(pts.size());
  metrics["rays"] = double(nrays);
  if (path_materials) metrics["path_rays"] = double(path_rays);
  metrics["seconds_trace"] = trace_s;
  metrics["rays_per_second"] = trace_s > 0 ? double(nrays) / trace_s : 0.0;
  metrics["diffuse_objects"] = double(diffuse_objects);
  metrics["specular_objects"] = double(n_obj - diffuse_objects);
  metrics["rays_saved_diffuse_skip"] = double(saved);
  return result;
}

}  // namespace iif::ipt
