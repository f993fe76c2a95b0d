#include "export/emission_map.h"

#include <unordered_map>

#include "render/triangle_footprint.h"

namespace iif {

Image render_emission_map(const RayScene& rays, const Camera& camera, const SubpixelSampling& sampling, size_t view,
                          const Emitters& emitters) {
  std::unordered_map<uint32_t, Vec3f> radiance;
  radiance.reserve(emitters.triangles.size());
  for (size_t i = 0; i < emitters.triangles.size(); ++i) radiance[emitters.triangles[i]] = emitters.radiance[i];
  Image out(camera.width, camera.height, 3, 0.0f);
  const int spp = sampling.spp;
  const float inv = 1.0f / float(spp);
  // Only where an emitter can be hit: every other pixel's average is exactly the 0 it starts at.
  const PixelMask where = triangle_footprint(rays.mesh(), camera, emitters.triangles);
  trace_view_runs(rays, camera, sampling, view, where, [&](int y, int x0, int x1, const GSample* row) {
    for (int x = x0; x < x1; ++x) {
      Vec3f sum(0.0f);
      for (int s = 0; s < spp; ++s) {
        const GSample& g = row[size_t(x - x0) * spp + s];
        if (!g.valid()) continue;
        auto it = radiance.find(uint32_t(g.prim));
        if (it != radiance.end()) sum += it->second;
      }
      set_rgb(out, x, y, sum * inv);
    }
  });
  return out;
}

}  // namespace iif
