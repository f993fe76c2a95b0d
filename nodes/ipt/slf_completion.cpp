#include "ipt/slf_completion.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/rng.h"
#include "ipt/emitter_geometry.h"
#include "ipt/unseen_reflection.h"
#include "render/ray_scene.h"

namespace iif::ipt {
namespace {

struct UnseenPoint {
  uint32_t key, tri, index;  // voxel, triangle, point index within the triangle
  Vec3f position;
  bool operator<(const UnseenPoint& o) const {
    return key != o.key ? key < o.key : tri != o.tri ? tri < o.tri : index < o.index;
  }
};


// The points of triangle t on voxels lookup() does not answer (uniform in area, one RNG stream
// per triangle); counts every point and those outside the cube.
void unseen_points_of(const Mesh& mesh, uint32_t t, const SurfaceLightField& slf, size_t count, uint64_t seed,
                      std::vector<UnseenPoint>& out, size_t& outside) {
  Pcg32 rng(seed, t);
  for (size_t i = 0; i < count; ++i) {
    const float u1 = rng.uniform(), u2 = rng.uniform();
    const Vec3f p = triangle_point(mesh, t, u1, u2);
    const int64_t key = slf.voxel_key(p);
    if (key < 0) {
      ++outside;
      continue;
    }
    bool seen;
    slf.lookup(p, seen);
    if (!seen) out.push_back({uint32_t(key), t, uint32_t(i), p});
  }
}

}  // namespace

SlfCompletion complete_slf(const Mesh& mesh, const SurfaceLightField& slf, const EmitterSet& emitters,
                           const MaterialField& materials, const SlfCompletionOptions& o) {
  if (o.samples < 1) throw std::invalid_argument("complete_slf: samples >= 1");
  if (!(o.density > 0)) throw std::invalid_argument("complete_slf: density > 0");
  SlfCompletion out;
  const size_t n_tri = mesh.triangles.size();
  if (n_tri == 0 || slf.voxels() == 0) {  // nothing to complete from: no surface, or no reading at all
    out.slf = slf.completed({}, {});
    return out;
  }
  // Emitters sampled in proportion to their power (the emission is known here).
  std::vector<float> power;
  for (const Vec3f& le : emitters.emitters.radiance) power.push_back(std::max(luminance(le), 0.0f));
  EmitterGeometry em(mesh, emitters.emitters.triangles, power);
  const float h = slf.voxel_size();
  std::vector<size_t> count(n_tri, 0);
  for (uint32_t t = 0; t < n_tri; ++t)
    if (em.of_prim(t) < 0) count[t] = 1 + size_t(o.density * triangle_area(mesh, t) / (h * h));

  // Unseen sample points, gathered per block of triangles and joined in block order (deterministic).
  constexpr size_t kBlock = 1024;
  const size_t blocks = (n_tri + kBlock - 1) / kBlock;
  std::vector<std::vector<UnseenPoint>> found(blocks);
  std::vector<size_t> outside(blocks, 0);
  tbb::parallel_for(size_t(0), blocks, [&](size_t b) {
    for (size_t t = b * kBlock; t < std::min(n_tri, (b + 1) * kBlock); ++t)
      unseen_points_of(mesh, uint32_t(t), slf, count[t], o.seed, found[b], outside[b]);
  });
  std::vector<UnseenPoint> pts;
  for (size_t b = 0; b < blocks; ++b) {
    pts.insert(pts.end(), found[b].begin(), found[b].end());
    out.outside_points += outside[b];
  }
  for (size_t c : count) out.points += c;
  out.unseen_points = pts.size();
  std::sort(pts.begin(), pts.end());
  std::vector<size_t> first;  // start of each voxel's run in pts
  for (size_t i = 0; i < pts.size(); ++i)
    if (i == 0 || pts[i].key != pts[i - 1].key) first.push_back(i);
  first.push_back(pts.size());
  const size_t n_vox = first.size() - 1;

  RayScene rays(mesh, /*robust=*/false);
  const float eps = rays.scene_epsilon();
  std::vector<uint32_t> keys(n_vox);
  std::vector<Vec3f> values(n_vox);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n_vox, 64), [&](const tbb::blocked_range<size_t>& range) {
    enable_ftz_daz();
    UnseenHits hits;
    for (size_t v = range.begin(); v < range.end(); ++v) {
      const size_t begin = first[v], np = std::min<size_t>(first[v + 1] - begin, kPointsPerVoxel);
      hits.clear();
      for (size_t i = 0; i < np; ++i) {  // entries 2i, 2i + 1: the two sides of point i
        const UnseenPoint& p = pts[begin + i];
        const Vec3f n = triangle_normal(mesh, p.tri);
        hits.add(p.position, n, p.tri, mesh, Vec3f(1));
        hits.add(p.position, -n, p.tri, mesh, Vec3f(1));
      }
      hits.query(materials);
      Pcg32 rng(o.seed ^ 0x9e3779b97f4a7c15ull, pts[begin].key);
      Vec3f side[2] = {Vec3f(0), Vec3f(0)};
      for (int s = 0; s < o.samples; ++s)
        for (int k = 0; k < 2; ++k) {
          Vec3f L(0);
          reflect_unseen(rays, em, slf, hits, 2 * (size_t(s) % np) + size_t(k), eps, rng,
                         [&](int e, int, const Vec3f& w) { L += w * emitters.emitters.radiance[size_t(e)]; }, L);
          side[k] += L;
        }
      keys[v] = pts[begin].key;
      values[v] = (luminance(side[0]) >= luminance(side[1]) ? side[0] : side[1]) / float(o.samples);
    }
  });
  out.rays = 4 * uint64_t(o.samples) * n_vox;  // per sample and side: one NEE + one cosine ray (at most)
  for (size_t v = 0; v < n_vox; ++v) out.mean_radiance += values[v];
  if (n_vox) out.mean_radiance = out.mean_radiance / float(n_vox);
  out.voxels = n_vox;
  out.slf = slf.completed(std::move(keys), std::move(values));
  return out;
}

}  // namespace iif::ipt
