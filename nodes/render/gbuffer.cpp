#include "render/gbuffer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/rng.h"
#include "iif/registry.h"

namespace iif {

GBuffer render_gbuffer(const RayScene& rays, const Camera& camera, int spp, bool jitter, uint64_t seed) {
  if (camera.width <= 0 || camera.height <= 0) throw std::invalid_argument("render_gbuffer: camera has no pixels");
  if (spp < 1) throw std::invalid_argument("render_gbuffer: spp must be >= 1");
  const bool centre_only = spp == 1 && !jitter;
  GBuffer g;
  g.width = camera.width;
  g.height = camera.height;
  g.spp = spp;
  g.samples.resize(size_t(g.width) * g.height * spp);
  const Mesh& mesh = rays.mesh();
  const bool have_ids = mesh.object_id.size() == mesh.triangles.size();

  // One row per task: enough work to amortise the task and FTZ/DAZ setup, rows are independent.
  tbb::parallel_for(tbb::blocked_range<int>(0, g.height), [&](const tbb::blocked_range<int>& range) {
    FtzDazScope ftz;
    std::vector<Ray> batch(size_t(g.width) * spp);
    std::vector<Hit> hits(batch.size());
    for (int y = range.begin(); y < range.end(); ++y) {
      for (int x = 0; x < g.width; ++x) {
        // The stream depends only on (seed, pixel), so the result is independent of scheduling.
        Pcg32 rng(mix_seed(seed, uint64_t(y) * uint64_t(g.width) + uint64_t(x)), 0x6275666665ull);
        for (int s = 0; s < spp; ++s) {
          float u = x + 0.5f, v = y + 0.5f;
          if (!centre_only) {
            u = x + rng.uniform();
            v = y + rng.uniform();
          }
          batch[size_t(x) * spp + s] = camera.ray(u, v);
        }
      }
      rays.intersect_many(batch.data(), hits.data(), batch.size());
      GSample* out = &g.samples[size_t(y) * g.width * spp];
      for (size_t i = 0; i < batch.size(); ++i) {
        const Hit& h = hits[i];
        GSample& s = out[i];
        if (!h.valid) {
          s = GSample{};
          continue;
        }
        s.position = rays.hit_position(h);
        // Shading normal: the geometric normal turned towards the viewer (meshes of scanned or
        // modelled rooms are not consistently wound, and every stage shades the visible side).
        s.normal = dot(h.ng, batch[i].dir) > 0 ? -h.ng : h.ng;
        s.prim = int32_t(h.prim);
        s.object = have_ids ? mesh.object_id[h.prim] : -1;
      }
    }
  });
  return g;
}

void GBuffers::serialize(Writer& w) const {
  w.pod<uint64_t>(views.size());
  for (const auto& v : views) {
    w.pod<int32_t>(v.width);
    w.pod<int32_t>(v.height);
    w.pod<int32_t>(v.spp);
    w.vec(v.samples);
  }
}

std::shared_ptr<const GBuffers> GBuffers::deserialize(Reader& r) {
  auto out = std::make_shared<GBuffers>();
  auto n = r.pod<uint64_t>();
  if (n > r.remaining()) throw FormatError("GBuffers: view count exceeds data");
  out->views.resize(n);
  for (auto& v : out->views) {
    v.width = r.pod<int32_t>();
    v.height = r.pod<int32_t>();
    v.spp = r.pod<int32_t>();
    v.samples = r.vec<GSample>();
    if (v.width < 0 || v.height < 0 || v.spp < 1 ||
        v.samples.size() != size_t(v.width) * size_t(v.height) * size_t(v.spp))
      throw FormatError("GBuffers: sample count does not match width x height x spp");
  }
  return out;
}

IIF_REGISTER_TYPE(GBuffers);

}  // namespace iif
