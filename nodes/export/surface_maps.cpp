#include "export/surface_maps.h"

#include <unordered_map>

namespace iif {

namespace {
std::unordered_map<uint32_t, Vec3f> emitter_lookup(const Emitters& emitters) {
  std::unordered_map<uint32_t, Vec3f> m;
  m.reserve(emitters.triangles.size());
  for (size_t i = 0; i < emitters.triangles.size(); ++i) m[emitters.triangles[i]] = emitters.radiance[i];
  return m;
}
}  // namespace

Image render_emission_map(const GBuffer& g, const Emitters& emitters) {
  auto le = emitter_lookup(emitters);
  Image out(g.width, g.height, 3, 0.0f);
  float inv = 1.0f / float(std::max(g.spp, 1));
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      Vec3f sum(0.0f);
      for (int s = 0; s < g.spp; ++s) {
        const GSample& gs = g.at(x, y, s);
        if (!gs.valid()) continue;
        auto it = le.find(uint32_t(gs.prim));
        if (it != le.end()) sum += it->second;
      }
      set_rgb(out, x, y, sum * inv);
    }
  return out;
}

SurfaceMaps render_surface_maps(const GBuffer& g, const MaterialField& field, int view, const Emitters& emitters) {
  SurfaceMaps m;
  m.albedo = Image(g.width, g.height, 3, 0.0f);
  m.roughness = Image(g.width, g.height, 1, 0.0f);
  m.metallic = Image(g.width, g.height, 1, 0.0f);
  m.emission = render_emission_map(g, emitters);
  // One batched query of every valid sample (the NGP field vectorises over points).
  std::vector<Vec3f> points;
  std::vector<int32_t> objects;
  std::vector<size_t> pixel;
  points.reserve(g.samples.size());
  for (size_t i = 0; i < g.samples.size(); ++i) {
    const GSample& s = g.samples[i];
    if (!s.valid()) continue;
    points.push_back(s.position);
    objects.push_back(s.object);
    pixel.push_back(i / size_t(std::max(g.spp, 1)));
  }
  std::vector<MaterialSample> out(points.size());
  if (!points.empty()) field.query(view, points.data(), objects.data(), points.size(), out.data());
  float inv = 1.0f / float(std::max(g.spp, 1));
  for (size_t i = 0; i < out.size(); ++i) {
    size_t p = pixel[i];
    for (int c = 0; c < 3; ++c) m.albedo.data[p * 3 + c] += out[i].albedo[c] * inv;
    m.roughness.data[p] += out[i].roughness * inv;
    m.metallic.data[p] += out[i].metallic * inv;
  }
  return m;
}

}  // namespace iif
