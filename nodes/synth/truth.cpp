#include "synth/truth.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace iif::synth {

ViewTruthMaps render_truth(const SynthRoom& room, const RayScene& rays, const Camera& cam, int gt_spp,
                           SubpixelPattern pattern, uint64_t seed) {
  const int W = cam.width, H = cam.height;
  ViewTruthMaps t;
  t.albedo = Image(W, H, 3);
  t.roughness = Image(W, H, 1);
  t.metallic = Image(W, H, 1);
  t.emission = Image(W, H, 3);
  t.ids.assign(size_t(W) * H, -1);
  t.emitter.assign(size_t(W) * H, 0);
  const float inv = 1.0f / float(gt_spp);
  tbb::parallel_for(tbb::blocked_range<int>(0, H), [&](const tbb::blocked_range<int>& rows) {
    FtzDazScope ftz;
    std::vector<GSample> centre(static_cast<size_t>(W)), samples(static_cast<size_t>(W) * gt_spp);
    for (int y = rows.begin(); y < rows.end(); ++y) {
      trace_gbuffer_row(rays, cam, y, 1, SubpixelPattern::Centre, 0, centre.data());
      trace_gbuffer_row(rays, cam, y, gt_spp, pattern, seed, samples.data());
      for (int x = 0; x < W; ++x) {
        const size_t i = size_t(y) * W + x;
        const GSample& c = centre[size_t(x)];
        if (c.valid()) {
          t.ids[i] = c.object;
          t.emitter[i] = max_component(room.triangle_emission[size_t(c.prim)]) > 0;
        }
        Vec3f a(0.0f), e(0.0f);
        float r = 0, m = 0;
        for (int s = 0; s < gt_spp; ++s) {
          const GSample& g = samples[size_t(x) * gt_spp + s];
          if (!g.valid()) continue;
          PatternSample p = room.materials->sample(g.position, uint32_t(g.prim), g.object);
          a += p.albedo;
          r += p.roughness;
          m += p.metallic;
          e += room.triangle_emission[size_t(g.prim)];
        }
        set_rgb(t.albedo, x, y, a * inv);
        t.roughness.data[i] = r * inv;
        t.metallic.data[i] = m * inv;
        set_rgb(t.emission, x, y, e * inv);
      }
    }
  });
  return t;
}

}  // namespace iif::synth
