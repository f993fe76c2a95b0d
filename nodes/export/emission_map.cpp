#include "export/emission_map.h"

#include "render/triangle_footprint.h"

namespace iif {

EmissionMapper::EmissionMapper(const RayScene& rays, const Emitters& emitters)
    : rays_(rays), emitters_(emitters), slot_(rays.mesh().triangles.size(), -1) {
  for (size_t i = 0; i < emitters.triangles.size(); ++i)
    if (emitters.triangles[i] < slot_.size()) slot_[emitters.triangles[i]] = int32_t(i);
}

Image EmissionMapper::render(const Camera& camera, const SubpixelSampling& sampling, size_t view) const {
  Image out(camera.width, camera.height, 3, 0.0f);
  const int spp = sampling.spp;
  const float inv = 1.0f / float(spp);
  // Only where an emitter can be hit: every other pixel's average is exactly the 0 it starts at.
  const PixelMask where = triangle_footprint(rays_.mesh(), camera, emitters_.triangles);
  trace_view_runs(rays_, camera, sampling, view, where, [&](int y, int x0, int x1, const GSample* row) {
    for (int x = x0; x < x1; ++x) {
      Vec3f sum(0.0f);
      for (int s = 0; s < spp; ++s) {
        const GSample& g = row[size_t(x - x0) * spp + s];
        if (!g.valid()) continue;
        const int32_t i = slot_[size_t(g.prim)];
        if (i >= 0) sum += emitters_.radiance[size_t(i)];
      }
      set_rgb(out, x, y, sum * inv);
    }
  });
  return out;
}

}  // namespace iif
