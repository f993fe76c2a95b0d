#include "ipt/refine_observations.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/image.h"
#include "core/rng.h"
#include "ipt/training_pixels.h"

namespace iif::ipt {

CellGrid refine_grid(const Mesh& mesh, float cell_size, int resolution) {
  Vec3f lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
  for (const Vec3f& p : mesh.positions)
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], p[a]);
      hi[a] = std::max(hi[a], p[a]);
    }
  if (mesh.positions.empty()) lo = hi = Vec3f(0);
  const float extent = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z, 1e-6f});
  CellGrid g;
  g.cell_size = cell_size > 0 ? cell_size : extent / float(std::max(resolution, 1));
  if (extent / g.cell_size >= float((1 << CellGrid::kAxisBits) - 2))
    throw std::invalid_argument("cell size " + std::to_string(g.cell_size) + " gives more than 65534 cells along the scene's extent " +
                                std::to_string(extent));
  g.origin = lo - Vec3f(1e-4f * extent);  // a hit a rounding error below the box still has a cell
  return g;
}

namespace {

// Bilinear cache values at pixel (x, y) from the training grid around it; false: no neighbour.
struct CacheSample {
  Vec3f D{0};
  std::vector<Vec3f> S0, S1;
};

class ViewCacheGrid {
 public:
  ViewCacheGrid(const TransportCache& cache, const GBuffer& g, uint32_t view, size_t begin, size_t end)
      : cache_(cache), g_(g) {
    s_ = std::max(cache.stride, 1);
    offx_ = std::min(s_ / 2, g.width - 1);
    offy_ = std::min(s_ / 2, g.height - 1);
    gw_ = (g.width - offx_ + s_ - 1) / s_;
    gh_ = (g.height - offy_ + s_ - 1) / s_;
    index_.assign(size_t(std::max(gw_, 0)) * size_t(std::max(gh_, 0)), -1);
    for (size_t i = begin; i < end; ++i) {
      const TrainingPixel& tp = cache.pixels[i];
      if (tp.view != view) continue;
      const int gx = (int(tp.x) - offx_) / s_, gy = (int(tp.y) - offy_) / s_;
      if (gx >= 0 && gx < gw_ && gy >= 0 && gy < gh_) index_[size_t(gy) * gw_ + gx] = int64_t(i);
    }
  }
  bool on_grid(int x, int y) const { return (x - offx_) % s_ == 0 && (y - offy_) % s_ == 0 && x >= offx_ && y >= offy_; }

  bool sample(int x, int y, const Vec3f& eye, CacheSample& out) const {
    const GSample& hit = g_.at(x, y);
    const int L = int(cache_.levels.size());
    const double fx = double(x - offx_) / s_, fy = double(y - offy_) / s_;
    const int x0 = std::clamp(int(std::floor(fx)), 0, gw_ - 1), y0 = std::clamp(int(std::floor(fy)), 0, gh_ - 1);
    const int x1 = std::min(x0 + 1, gw_ - 1), y1 = std::min(y0 + 1, gh_ - 1);
    const double tx = std::clamp(fx - x0, 0.0, 1.0), ty = std::clamp(fy - y0, 0.0, 1.0);
    const float plane_tol = 0.02f * length(hit.position - eye);
    const int gxs[4] = {x0, x1, x0, x1}, gys[4] = {y0, y0, y1, y1};
    // A tiny floor keeps a neighbour usable where the bilinear weight of the others is zero.
    const double ws[4] = {(1 - tx) * (1 - ty) + 1e-4, tx * (1 - ty) + 1e-4, (1 - tx) * ty + 1e-4, tx * ty + 1e-4};
    double wsum = 0;
    double acc[3 + 6 * 64] = {};
    const int floats = 3 + 6 * L;
    int used = 0;
    for (int k = 0; k < 4; ++k) {
      // At the grid's border a corner may repeat (x1 == x0): its weights add up, which the
      // normalisation below turns into the same average.
      const int64_t i = index_[size_t(gys[k]) * gw_ + gxs[k]];
      if (i < 0) continue;
      if (cache_.object[size_t(i)] != hit.object || cache_.sees_emitter[size_t(i)]) continue;
      const TrainingPixel& tp = cache_.pixels[size_t(i)];
      const GSample& nb = g_.at(tp.x, tp.y);
      if (dot(nb.normal, hit.normal) < 0.9f) continue;
      if (std::abs(dot(hit.normal, cache_.position[size_t(i)] - hit.position)) > plane_tol) continue;
      ++used;
      const double w = ws[k];
      wsum += w;
      const Vec3f D = cache_.D(size_t(i));
      for (int c = 0; c < 3; ++c) acc[c] += w * D[c];
      for (int l = 0; l < L; ++l) {
        const Vec3f s0 = cache_.S0(size_t(i), l), s1 = cache_.S1(size_t(i), l);
        for (int c = 0; c < 3; ++c) {
          acc[3 + 3 * l + c] += w * s0[c];
          acc[3 + 3 * L + 3 * l + c] += w * s1[c];
        }
      }
    }
    if (!used || wsum <= 0) return false;
    for (int f = 0; f < floats; ++f) acc[f] /= wsum;
    out.D = Vec3f(float(acc[0]), float(acc[1]), float(acc[2]));
    out.S0.resize(size_t(L));
    out.S1.resize(size_t(L));
    for (int l = 0; l < L; ++l) {
      out.S0[size_t(l)] = Vec3f(float(acc[3 + 3 * l]), float(acc[4 + 3 * l]), float(acc[5 + 3 * l]));
      out.S1[size_t(l)] = Vec3f(float(acc[3 + 3 * L + 3 * l]), float(acc[4 + 3 * L + 3 * l]), float(acc[5 + 3 * L + 3 * l]));
    }
    return true;
  }

 private:
  const TransportCache& cache_;
  const GBuffer& g_;
  int s_ = 1, offx_ = 0, offy_ = 0, gw_ = 0, gh_ = 0;
  std::vector<int64_t> index_;  // cache index per training-grid position, -1 where none
};

// The specular integrals at roughness r, interpolated linearly between the cache levels as the fit does.
Vec3f at_roughness(const std::vector<float>& levels, const std::vector<Vec3f>& s, float r) {
  const int L = int(levels.size());
  if (L == 1) return s[0];
  int l = 0;
  while (l < L - 2 && r > levels[size_t(l + 1)]) ++l;
  const float u = std::clamp((r - levels[size_t(l)]) / (levels[size_t(l + 1)] - levels[size_t(l)]), 0.0f, 1.0f);
  return s[size_t(l)] * (1 - u) + s[size_t(l + 1)] * u;
}

}  // namespace

std::vector<RefineObservation> gather_observations(const Scene& scene, const GBuffers& gbuffers,
                                                   const TransportCache& cache, const MaterialField& field,
                                                   const CellGrid& grid, const ObservationOptions& o,
                                                   ObservationCounts& counts) {
  if (cache.levels.size() > 64) throw std::invalid_argument("gather_observations: more than 64 cache levels");
  const size_t V = std::min(scene.views.size(), gbuffers.views.size());
  // Each view's range of cache pixels (the cache is view-major).
  std::vector<size_t> first(V + 1, cache.size());
  for (size_t i = cache.size(); i-- > 0;)
    if (cache.pixels[i].view < V) first[cache.pixels[i].view] = i;
  for (size_t v = V; v-- > 0;) first[v] = std::min(first[v], first[v + 1]);
  const uint64_t keep_below = o.pixel_fraction >= 1.0 ? ~uint64_t(0)
                                                      : uint64_t(std::max(o.pixel_fraction, 0.0) * 18446744073709551615.0);

  std::vector<std::vector<RefineObservation>> per_view(V);
  std::vector<ObservationCounts> per_count(V);
  tbb::parallel_for(size_t(0), V, [&](size_t v) {
    if (!view_on(o.view_used.empty() ? nullptr : &o.view_used, v)) return;
    const GBuffer& g = gbuffers.views[v];
    const View& view = scene.views[v];
    size_t end = first[v];
    while (end < cache.size() && cache.pixels[end].view == v) ++end;
    ViewCacheGrid cg(cache, g, uint32_t(v), first[v], end);
    const Vec3f eye = view.camera.c2w.translation();
    ObservationCounts& n = per_count[v];
    std::vector<Vec3f> pts;
    std::vector<int32_t> objs;
    std::vector<CacheSample> samples;
    std::vector<std::pair<int, int>> xy;
    CacheSample cs;
    for (int y = 0; y < g.height; ++y)
      for (int x = 0; x < g.width; ++x) {
        const GSample& hit = g.at(x, y);
        if (!hit.valid()) continue;
        if (!o.all_pixels && !cg.on_grid(x, y)) continue;
        if (keep_below != ~uint64_t(0) && mix_seed(o.seed, v, uint64_t(y) * uint64_t(g.width) + uint64_t(x)) > keep_below)
          continue;
        if (hit.object >= 0 && size_t(hit.object) < o.object_skipped.size() && o.object_skipped[size_t(hit.object)]) {
          ++n.skipped_object;
          continue;
        }
        if (!cg.sample(x, y, eye, cs)) {
          ++n.no_cache;
          continue;
        }
        pts.push_back(hit.position);
        objs.push_back(hit.object);
        samples.push_back(cs);
        xy.emplace_back(x, y);
      }
    std::vector<MaterialSample> mats(pts.size());
    if (!pts.empty()) field.query(int(v), pts.data(), objs.data(), pts.size(), mats.data());
    auto& out = per_view[v];
    for (size_t q = 0; q < pts.size(); ++q) {
      const MaterialSample& m = mats[q];
      if (m.metallic > o.max_metallic) {
        ++n.skipped_metallic;
        continue;
      }
      RefineObservation ob;
      if (!grid.key(objs[q], pts[q], ob.cell)) {
        ++n.outside_grid;
        continue;
      }
      const float r = std::clamp(m.roughness, 0.02f, 1.0f), mm = std::clamp(m.metallic, 0.0f, 1.0f);
      const Vec3f s0 = at_roughness(cache.levels, samples[q].S0, r), s1 = at_roughness(cache.levels, samples[q].S1, r);
      ob.albedo = m.albedo;
      ob.coef = samples[q].D * (1 - mm) + s0 * mm;
      ob.rest = s0 * (0.04f * (1 - mm)) + s1;
      ob.observed = rgb_at(view.image, xy[q].first, xy[q].second);
      ob.exposure = view.exposure > 0 ? view.exposure : 1.0f;
      ob.view = uint32_t(v);
      out.push_back(ob);
    }
    n.used = out.size();
  });
  std::vector<RefineObservation> all;
  for (size_t v = 0; v < V; ++v) {
    all.insert(all.end(), per_view[v].begin(), per_view[v].end());
    counts.used += per_count[v].used;
    counts.skipped_object += per_count[v].skipped_object;
    counts.skipped_metallic += per_count[v].skipped_metallic;
    counts.no_cache += per_count[v].no_cache;
    counts.outside_grid += per_count[v].outside_grid;
  }
  std::stable_sort(all.begin(), all.end(), [](const RefineObservation& a, const RefineObservation& b) { return a.cell < b.cell; });
  return all;
}

}  // namespace iif::ipt
