#include "ipt/transport_cache.h"

#include <Imath/half.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/rng.h"
#include "render/brdf.h"

namespace iif::ipt {

float half_to_float(uint16_t h) { return imath_half_to_float(h); }
uint16_t float_to_half(float f) {
  // Clamp to the half range so that huge radiance saturates at 65504 instead of becoming inf.
  return imath_float_to_half(std::clamp(f, -65504.0f, 65504.0f));
}

uint64_t IncidentLight::trace(const Ray* rays, size_t n, Vec3f* out, Pcg32& rng, Vec3f* emitted_out) const {
  // The SLF-terminated rays: their probes (slot prefetched) and where their values go.
  thread_local std::vector<SurfaceLightField::Probe> probes;
  thread_local std::vector<uint32_t> idx;
  probes.clear();
  idx.clear();
  uint64_t extra = 0;
  const Mesh& mesh = rays_.mesh();
  const bool paths = path_.materials && path_.max_depth > 1;
  CacheHits16 hk;
  for (size_t base = 0; base < n; base += 16) {
    const size_t m = std::min<size_t>(16, n - base);
    fast_->intersect16(rays + base, m, hk);
    for (size_t k = 0; k < m; ++k) {
      const size_t i = base + k;
      const int32_t prim = hk.prim[k];
      if (emitted_out) emitted_out[i] = Vec3f(0);
      if (prim < 0) {
        out[i] = Vec3f(0);
        continue;
      }
      const int e = em_.of_prim(uint32_t(prim));
      if (e >= 0) {
        out[i] = emitted(e, uint32_t(prim), rays[i].dir);
        if (emitted_out) emitted_out[i] = out[i];
        continue;
      }
      const Vec3f x = rays[i].origin + rays[i].dir * hk.t[k];
      if (paths) {
        const uint32_t p = uint32_t(prim);
        int32_t object = p < mesh.object_id.size() ? int32_t(mesh.object_id[p]) : -1;
        BrdfParams mat = path_.materials->at(x, p, object);
        if (!(mat.roughness > path_.slf_roughness)) {
          Hit h;
          h.valid = true;
          h.t = hk.t[k];
          h.prim = p;
          h.u = hk.u[k];
          h.v = hk.v[k];
          h.ng = rays_.triangle_normal(p);
          Vec3f from_emitters;
          out[i] = continue_path(rays[i], h, mat, rng, extra, from_emitters);
          if (emitted_out) emitted_out[i] = from_emitters;
          continue;
        }
      }
      probes.push_back(slf_.probe(x));
      idx.push_back(uint32_t(i));
    }
  }
  for (size_t k = 0; k < idx.size(); ++k) out[idx[k]] = slf_.value(probes[k]);
  return extra;
}

Vec3f IncidentLight::continue_path(Ray ray, Hit h, BrdfParams m, Pcg32& rng, uint64_t& extra,
                                   Vec3f& emitted_part) const {
  const Mesh& mesh = rays_.mesh();
  const float eps = rays_.scene_epsilon();
  Vec3f throughput(1), L(0);
  emitted_part = Vec3f(0);
  for (int depth = 1;; ++depth) {
    // h: a valid hit on a non-emitter with material m, at the depth-th hit of Li's path.
    const Vec3f x = rays_.hit_position(h);
    if (m.roughness > path_.slf_roughness || depth >= path_.max_depth) {
      L += throughput * slf_.lookup(x);
      break;
    }
    const Vec3f wo = -ray.dir;
    const Vec3f n = dot(h.ng, wo) >= 0 ? h.ng : -h.ng;
    BrdfSample bs;
    float u1 = rng.uniform(), u2 = rng.uniform(), u3 = rng.uniform();
    if (!brdf_sample(m, n, wo, u1, u2, u3, bs)) break;
    throughput = throughput * bs.weight;
    if (!(max_component(throughput) > 0) || !is_finite(throughput)) break;
    ray = Ray{x + n * eps, bs.wi};
    h = rays_.intersect(ray);
    ++extra;
    if (!h.valid) break;
    int e = em_.of_prim(h.prim);
    if (e >= 0) {
      emitted_part = throughput * emitted(e, h.prim, ray.dir);
      L += emitted_part;
      break;
    }
    int32_t object = h.prim < mesh.object_id.size() ? int32_t(mesh.object_id[h.prim]) : -1;
    m = path_.materials->at(rays_.hit_position(h), h.prim, object);
  }
  return L;
}

namespace {

// One point's integrals from its sample radiances Li (in sample order: the same sums, in the
// same order, as one ray at a time) into v (cache_floats(L) floats; Le untouched).
void accumulate_point(const CachePoint& cp, const CacheOptions& o, const CacheSampleRay* samples, const Vec3f* Li,
                      size_t n, std::vector<Vec3f>& s0, std::vector<Vec3f>& s1, float* v) {
  const int L = int(o.levels.size());
  Vec3f d(0);
  std::fill(s0.begin(), s0.end(), Vec3f(0));
  std::fill(s1.begin(), s1.end(), Vec3f(0));
  for (size_t i = 0; i < n; ++i) {
    const CacheSampleRay& sr = samples[i];
    if (sr.slot == 0) {
      d += Li[i];
    } else {
      s0[size_t(sr.slot - 1)] += Li[i] * sr.w0;
      s1[size_t(sr.slot - 1)] += Li[i] * sr.w1;
    }
  }
  if (o.diffuse_spp > 0) d = d / float(o.diffuse_spp);
  v[0] = d.x, v[1] = d.y, v[2] = d.z;
  for (int l = 0; l < L; ++l) {
    if (!cp.specular && l != L - 1) continue;
    const int spp = o.level_spp[l];
    Vec3f a = s0[l], b = s1[l];
    if (spp > 0) {
      a = a / float(spp);
      b = b / float(spp);
    }
    for (int c = 0; c < 3; ++c) {
      v[3 + 3 * l + c] = a[c];
      v[3 + 3 * L + 3 * l + c] = b[c];
    }
  }
  if (!cp.specular)  // the skip: every level holds the roughness-1 values
    for (int l = 0; l < L - 1; ++l)
      for (int c = 0; c < 3; ++c) {
        v[3 + 3 * l + c] = v[3 + 3 * (L - 1) + c];
        v[3 + 3 * L + 3 * l + c] = v[3 + 3 * L + 3 * (L - 1) + c];
      }
}

}  // namespace

uint64_t integrate_cache(const IncidentLight& li, const EmitterGeometry& em, const std::vector<Vec3f>& le,
                         const std::vector<CachePoint>& points, const CacheOptions& o, float eps,
                         std::vector<float>& out, uint64_t* path_rays, std::vector<float>* emitter_part) {
  const int L = int(o.levels.size());
  if (int(o.level_spp.size()) != L) throw std::invalid_argument("CacheOptions: one spp per roughness level expected");
  const int F = cache_floats(L);
  size_t max_rays = size_t(std::max(o.diffuse_spp, 0));
  for (int spp : o.level_spp) max_rays += size_t(std::max(spp, 0));
  out.assign(points.size() * F, 0.0f);
  if (emitter_part) emitter_part->assign(points.size() * F, 0.0f);
  std::vector<uint64_t> rays_per_point(points.size(), 0), extra_per_point(points.size(), 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, points.size(), 16), [&](const tbb::blocked_range<size_t>& r) {
    FtzDazScope ftz;
    // Per-task scratch: one point's rays are generated, traced and shaded as one batch.
    std::vector<CacheSampleRay> samples(max_rays);
    std::vector<Ray> rays(max_rays);
    std::vector<Vec3f> Li(max_rays), Li_emitters(emitter_part ? max_rays : 0);
    std::vector<Vec3f> s0(static_cast<size_t>(L)), s1(static_cast<size_t>(L));
    for (size_t p = r.begin(); p < r.end(); ++p) {
      const CachePoint& cp = points[p];
      float* v = &out[p * F];
      int own = cp.prim >= 0 ? em.of_prim(uint32_t(cp.prim)) : -1;
      if (own >= 0) {
        const Vec3f& e = le[size_t(own)];
        v[F - 3] = e.x, v[F - 2] = e.y, v[F - 1] = e.z;
      }
      const size_t n = cache_sample_rays(cp, p, o, samples.data());
      const Vec3f origin = cp.position + cp.normal * eps;
      for (size_t i = 0; i < n; ++i) rays[i] = Ray{origin, samples[i].dir};
      Pcg32 path_rng(o.seed ^ 0x9e3779b97f4a7c15ull, p);  // the path continuation's own stream
      const uint64_t extra =
          li.trace(rays.data(), n, Li.data(), path_rng, emitter_part ? Li_emitters.data() : nullptr);
      accumulate_point(cp, o, samples.data(), Li.data(), n, s0, s1, v);
      if (emitter_part) accumulate_point(cp, o, samples.data(), Li_emitters.data(), n, s0, s1, &(*emitter_part)[p * F]);
      rays_per_point[p] = n + extra;
      extra_per_point[p] = extra;
    }
  });
  uint64_t total = 0, extra = 0;
  for (auto n : rays_per_point) total += n;
  for (auto n : extra_per_point) extra += n;
  if (path_rays) *path_rays = extra;
  return total;
}

namespace {

void set_halves(std::vector<uint16_t>& halves, size_t pixels, int F, size_t i, const float* values) {
  if (halves.size() < (i + 1) * F) halves.resize(pixels * F);
  for (int k = 0; k < F; ++k) halves[i * F + k] = float_to_half(values[k]);
}

}  // namespace

void TransportCache::set(size_t i, const float* values) {
  set_halves(data, pixels.size(), floats_per_pixel(), i, values);
}

void TransportCache::set_emitter_part(size_t i, const float* values) {
  set_halves(emitter_data, pixels.size(), floats_per_pixel(), i, values);
}

Vec3f TransportCache::get(const std::vector<uint16_t>& halves, size_t i, int off) const {
  const uint16_t* p = &halves[i * floats_per_pixel() + off];
  return {half_to_float(p[0]), half_to_float(p[1]), half_to_float(p[2])};
}

void TransportCache::serialize(Writer& w) const {
  w.vec(levels);
  w.pod<int32_t>(stride);
  w.vec(pixels);
  w.vec(object);
  w.vec(prim);
  w.vec(position);
  w.vec(cos_view);
  w.vec(sees_emitter);
  w.vec(object_specular);
  w.vec(data);
  w.vec(emitter_data);
  w.pod(rays);
}

std::shared_ptr<const TransportCache> TransportCache::deserialize(Reader& r) {
  auto c = std::make_shared<TransportCache>();
  c->levels = r.vec<float>();
  c->stride = r.pod<int32_t>();
  c->pixels = r.vec<TrainingPixel>();
  c->object = r.vec<int32_t>();
  c->prim = r.vec<int32_t>();
  c->position = r.vec<Vec3f>();
  c->cos_view = r.vec<float>();
  c->sees_emitter = r.vec<uint8_t>();
  c->object_specular = r.vec<uint8_t>();
  c->data = r.vec<uint16_t>();
  c->emitter_data = r.vec<uint16_t>();
  c->rays = r.pod<uint64_t>();
  size_t n = c->pixels.size();
  if (c->object.size() != n || c->prim.size() != n || c->position.size() != n || c->cos_view.size() != n || c->sees_emitter.size() != n ||
      c->data.size() != n * size_t(c->floats_per_pixel()) ||
      (!c->emitter_data.empty() && c->emitter_data.size() != c->data.size()))
    throw FormatError("TransportCache: array sizes disagree");
  return c;
}

void denoise_cache(const std::vector<TrainingPixel>& pixels, int stride, const std::vector<CachePoint>& points,
                   const std::vector<int32_t>& object, const std::vector<Vec3f>& cam,
                   const std::vector<std::pair<int, int>>& view_size, int levels, int radius,
                   std::vector<float>& values) {
  const int F = cache_floats(levels);
  const int filtered = F - 3;  // everything but Le
  const size_t n = pixels.size();
  std::vector<float> out(values);
  // Pixels are view-major: find each view's range and index its grid.
  size_t begin = 0;
  while (begin < n) {
    size_t end = begin;
    uint32_t view = pixels[begin].view;
    while (end < n && pixels[end].view == view) ++end;
    const int width = view_size[view].first, height = view_size[view].second;
    std::vector<int32_t> grid(size_t(width) * height, -1);
    for (size_t i = begin; i < end; ++i) grid[size_t(pixels[i].y) * width + pixels[i].x] = int32_t(i);
    const Vec3f eye = cam[view];
    tbb::parallel_for(tbb::blocked_range<size_t>(begin, end, 256), [&](const tbb::blocked_range<size_t>& r) {
      std::vector<double> acc(filtered);
      for (size_t i = r.begin(); i < r.end(); ++i) {
        if (points[i].prim < 0) continue;
        std::fill(acc.begin(), acc.end(), 0.0);
        double wsum = 0;
        float di = length(points[i].position - eye);
        for (int dy = -radius; dy <= radius; ++dy)
          for (int dx = -radius; dx <= radius; ++dx) {
            int x = int(pixels[i].x) + dx * stride, y = int(pixels[i].y) + dy * stride;
            if (x < 0 || y < 0 || x >= width || y >= height) continue;
            int32_t j = grid[size_t(y) * width + x];
            if (j < 0 || object[size_t(j)] != object[i]) continue;
            float nn = dot(points[i].normal, points[size_t(j)].normal);
            if (nn <= 0) continue;
            float dj = length(points[size_t(j)].position - eye);
            float rel = std::abs(dj - di) / std::max(di, 1e-6f);
            double w = std::exp(-(dx * dx + dy * dy) / (2.0 * radius * radius) - (1 - nn) / 0.02 - rel / 0.02);
            wsum += w;
            for (int k = 0; k < filtered; ++k) acc[k] += w * values[size_t(j) * F + k];
          }
        if (wsum > 0)
          for (int k = 0; k < filtered; ++k) out[i * F + k] = float(acc[k] / wsum);
      }
    });
    begin = end;
  }
  values.swap(out);
}

}  // namespace iif::ipt
