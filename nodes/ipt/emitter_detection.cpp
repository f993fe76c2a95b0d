#include "ipt/emitter_detection.h"

#include <algorithm>
#include <unordered_map>

#include "ipt/surface_light_field.h"

namespace iif::ipt {

TriangleObservations observe_triangles(const Scene& scene, const GBuffers& gb, const MonotoneCrf& crf) {
  const size_t T = scene.mesh.triangles.size();
  // Pixel sums over the normal views and over the brackets apart (the brackets' channels read as
  // the median exposure would clip them); radiance over every view.
  std::vector<double> px(3 * T, 0.0), px_bracket(3 * T, 0.0), rad(3 * T, 0.0);
  std::vector<uint32_t> normal(T, 0);
  TriangleObservations o;
  o.count.assign(T, 0);
  o.clipped.assign(T, 0);
  const float e_median = median_exposure(scene);
  const std::vector<uint8_t> normal_view = normal_views(scene);
  for (size_t v = 0; v < gb.views.size() && v < scene.views.size(); ++v) {
    const auto& g = gb.views[v];
    const auto& view = scene.views[v];
    if (view.image.width != g.width || view.image.height != g.height) continue;
    const bool bracket = !view_on(&normal_view, v);
    for (int y = 0; y < g.height; ++y)
      for (int x = 0; x < g.width; ++x) {
        const GSample& s = g.at(x, y);
        if (!s.valid() || size_t(s.prim) >= T) continue;
        const Vec3f p = rgb_at(view.image, x, y), r = observed_radiance(scene, view, x, y, crf);
        for (int c = 0; c < 3; ++c) {
          if (bracket)
            px_bracket[3 * s.prim + c] += r[c] * e_median >= 1.0f ? 1.0f : p[c];
          else
            px[3 * s.prim + c] += p[c];
          rad[3 * s.prim + c] += r[c];
        }
        normal[s.prim] += !bracket;
        const bool clipped = scene.ldr && max_component(p) >= kSaturatedPixel;  // as read: what the input lost
        o.count[s.prim]++;
        o.clipped[s.prim] += clipped;
        o.pixels++;
        o.saturated += clipped;
      }
  }
  o.mean_pixel.assign(T, Vec3f(0));
  o.mean_radiance.assign(T, Vec3f(0));
  for (size_t t = 0; t < T; ++t) {
    if (!o.count[t]) continue;
    const double n = o.count[t];
    // The normal views decide where they see the triangle; only a triangle that brackets alone
    // see is judged by the brackets' reading.
    const bool by_normal = normal[t] > 0;
    const double m = by_normal ? normal[t] : n - normal[t];
    const std::vector<double>& sum = by_normal ? px : px_bracket;
    o.mean_pixel[t] = Vec3f(float(sum[3 * t] / m), float(sum[3 * t + 1] / m), float(sum[3 * t + 2] / m));
    o.mean_radiance[t] = Vec3f(float(rad[3 * t] / n), float(rad[3 * t + 1] / n), float(rad[3 * t + 2] / n));
  }
  return o;
}

DetectedEmitters detect_emitters(const Scene& scene, const TriangleObservations& obs, const DetectionOptions& o) {
  DetectedEmitters d;
  for (size_t t = 0; t < obs.count.size(); ++t) {
    if (obs.count[t] < std::max<uint32_t>(o.min_pixels, 1)) continue;
    bool emits = scene.ldr ? max_component(obs.mean_pixel[t]) > o.ldr_threshold
                           : max_component(obs.mean_radiance[t]) > o.hdr_threshold;
    if (emits) {
      d.triangles.push_back(uint32_t(t));
      d.initial_radiance.push_back(obs.mean_radiance[t]);
    }
  }
  if (o.min_object_fraction <= 0 || d.triangles.empty()) return d;

  const auto& object_id = scene.mesh.object_id;
  auto object_of = [&](size_t t) { return t < object_id.size() ? object_id[t] : int32_t(-1); };
  std::unordered_map<int32_t, std::pair<uint64_t, uint64_t>> pixels;  // object -> (seen, on detections)
  for (size_t t = 0; t < obs.count.size(); ++t) pixels[object_of(t)].first += obs.count[t];
  for (uint32_t t : d.triangles) pixels[object_of(t)].second += obs.count[t];
  DetectedEmitters kept;
  for (size_t i = 0; i < d.triangles.size(); ++i) {
    const auto& [seen, lit] = pixels[object_of(d.triangles[i])];
    if (double(lit) >= double(o.min_object_fraction) * double(seen)) {
      kept.triangles.push_back(d.triangles[i]);
      kept.initial_radiance.push_back(d.initial_radiance[i]);
    } else {
      kept.rejected_inconsistent++;
    }
  }
  return kept;
}

std::vector<uint32_t> grow_unobserved(const Scene& scene, const TriangleObservations& obs,
                                      const std::vector<uint32_t>& emitters) {
  // Breadth-first flood fill over vertex -> triangle incidence.
  const Mesh& mesh = scene.mesh;
  const size_t T = mesh.triangles.size();
  std::vector<std::vector<uint32_t>> at_vertex(mesh.positions.size());
  for (size_t t = 0; t < T; ++t)
    for (uint32_t v : mesh.triangles[t])
      if (v < at_vertex.size()) at_vertex[v].push_back(uint32_t(t));
  std::vector<uint8_t> in(T, 0);
  std::vector<uint32_t> queue;
  for (uint32_t t : emitters)
    if (t < T && !in[t]) {
      in[t] = 1;
      queue.push_back(t);
    }
  auto object_of = [&](size_t t) { return t < mesh.object_id.size() ? mesh.object_id[t] : -1; };
  std::vector<uint32_t> grown;
  for (size_t q = 0; q < queue.size(); ++q) {
    const uint32_t t = queue[q];
    for (uint32_t v : mesh.triangles[t]) {
      if (v >= at_vertex.size()) continue;
      for (uint32_t n : at_vertex[v]) {
        if (in[n] || n >= obs.count.size() || obs.count[n] != 0 || object_of(n) != object_of(t)) continue;
        in[n] = 1;
        queue.push_back(n);
        grown.push_back(n);
      }
    }
  }
  std::sort(grown.begin(), grown.end());
  return grown;
}

}  // namespace iif::ipt
