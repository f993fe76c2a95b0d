#include "ipt/emitter_reflection.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "core/rng.h"
#include "render/brdf.h"

namespace iif::ipt {

Vec3f EmitterReflection::outgoing(int e, int side, const std::vector<Vec3f>& le) const {
  Vec3f L = le[size_t(e)];
  if (empty()) return L;
  L += slf[size_t(side)][size_t(e)];
  for (const auto& [f, w] : from_emitters[size_t(side)][size_t(e)]) L += w * le[f];
  return L;
}

std::array<std::vector<Vec3f>, 2> EmitterReflection::outgoing_all(const std::vector<Vec3f>& le) const {
  std::array<std::vector<Vec3f>, 2> out;
  for (int side = 0; side < 2; ++side) {
    out[size_t(side)].resize(le.size());
    for (size_t e = 0; e < le.size(); ++e) out[size_t(side)][e] = outgoing(int(e), side, le);
  }
  return out;
}

EmitterReflection emitter_reflection(const RayScene& rays, const EmitterGeometry& em, const SurfaceLightField& slf,
                                     const MaterialField& materials, int samples, uint64_t seed) {
  EmitterReflection out;
  const size_t E = em.size();
  if (samples <= 0 || E == 0) return out;
  const Mesh& mesh = rays.mesh();
  const float eps = rays.scene_epsilon();
  for (int side = 0; side < 2; ++side) {
    out.slf[size_t(side)].assign(E, Vec3f(0));
    out.from_emitters[size_t(side)].assign(E, {});
  }
  tbb::parallel_for(tbb::blocked_range<size_t>(0, E, 1), [&](const tbb::blocked_range<size_t>& range) {
    const size_t n = size_t(samples);
    std::vector<Vec3f> points(n);
    std::vector<int32_t> objects(n);
    std::vector<MaterialSample> mats(n);
    for (size_t e = range.begin(); e < range.end(); ++e) {
      const uint32_t tri = em.triangle(int(e));
      const Vec3f ng = triangle_normal(mesh, tri);
      Pcg32 rng(seed, e);
      for (int s = 0; s < samples; ++s) {
        const float u1 = rng.uniform(), u2 = rng.uniform();
        points[size_t(s)] = em.point(int(e), u1, u2);
        objects[size_t(s)] = tri < mesh.object_id.size() ? mesh.object_id[tri] : -1;
      }
      materials.query(-1, points.data(), objects.data(), points.size(), mats.data());
      for (int side = 0; side < 2; ++side) {
        const Frame frame(side == 0 ? ng : -ng);
        Vec3f sum(0);
        std::vector<std::pair<uint32_t, Vec3f>> weights;
        for (int s = 0; s < samples; ++s) {
          const Vec3f kd = mats[size_t(s)].albedo * (1.0f - mats[size_t(s)].metallic) / float(samples);
          const float u1 = rng.uniform(), u2 = rng.uniform();
          const Vec3f wi = frame.to_world(sample_cosine_hemisphere(u1, u2));
          const Hit h = rays.intersect(Ray{points[size_t(s)] + frame.n * eps, wi});
          if (!h.valid) continue;
          const int f = em.of_prim(h.prim);
          if (f < 0) {
            sum += kd * slf.lookup(rays.hit_position(h));
            continue;
          }
          auto it = std::find_if(weights.begin(), weights.end(), [&](const auto& p) { return p.first == uint32_t(f); });
          if (it == weights.end()) weights.emplace_back(uint32_t(f), kd);
          else it->second += kd;
        }
        std::sort(weights.begin(), weights.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
        out.slf[size_t(side)][e] = sum;
        out.from_emitters[size_t(side)][e] = std::move(weights);
      }
    }
  });
  return out;
}

}  // namespace iif::ipt
