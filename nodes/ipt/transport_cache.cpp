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

uint64_t integrate_cache(const IncidentLight& li, const EmitterGeometry& em, const std::vector<Vec3f>& le,
                         const std::vector<CachePoint>& points, const CacheOptions& o, float eps,
                         std::vector<float>& out) {
  const int L = int(o.levels.size());
  if (int(o.level_spp.size()) != L) throw std::invalid_argument("CacheOptions: one spp per roughness level expected");
  const int F = cache_floats(L);
  out.assign(points.size() * F, 0.0f);
  std::vector<uint64_t> rays_per_point(points.size(), 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, points.size(), 64), [&](const tbb::blocked_range<size_t>& r) {
    enable_ftz_daz();
    for (size_t p = r.begin(); p < r.end(); ++p) {
      const CachePoint& cp = points[p];
      float* v = &out[p * F];
      int own = cp.prim >= 0 ? em.of_prim(uint32_t(cp.prim)) : -1;
      if (own >= 0) {
        const Vec3f& e = le[size_t(own)];
        v[F - 3] = e.x, v[F - 2] = e.y, v[F - 1] = e.z;
      }
      Pcg32 rng(o.seed, p);
      const Frame frame(cp.normal);
      const Vec3f origin = cp.position + cp.normal * eps;
      uint64_t nrays = 0;
      Vec3f d(0);
      for (int s = 0; s < o.diffuse_spp; ++s) {
        float u1 = rng.uniform(), u2 = rng.uniform();
        Vec3f wi = frame.to_world(sample_cosine_hemisphere(u1, u2));
        d += li(origin, wi);
        ++nrays;
      }
      if (o.diffuse_spp > 0) d = d / float(o.diffuse_spp);
      v[0] = d.x, v[1] = d.y, v[2] = d.z;
      const float nv = dot(cp.normal, cp.wo);
      for (int l = 0; l < L; ++l) {
        if (!cp.specular && l != L - 1) continue;
        const float rough = o.levels[l];
        Vec3f s0(0), s1(0);
        const int spp = o.level_spp[l];
        for (int s = 0; s < spp; ++s) {
          float u1 = rng.uniform(), u2 = rng.uniform();
          if (nv <= 0) continue;
          Vec3f h = frame.to_world(sample_ggx_half(u1, u2, rough));
          float vh = dot(cp.wo, h);
          if (vh <= 0) continue;
          Vec3f wi = h * (2 * vh) - cp.wo;
          float nl = dot(cp.normal, wi), nh = dot(cp.normal, h);
          if (nl <= 0 || nh <= 0) continue;
          // f_spec,F=1 * cos / pdf with pdf = D(h) (n.h) / (4 v.h).
          float w = smith_G1(nl, rough) * smith_G1(nv, rough) * vh / (nv * nh);
          float c = std::pow(1 - vh, 5.0f);
          Vec3f Li = li(origin, wi);
          ++nrays;
          s0 += Li * (w * (1 - c));
          s1 += Li * (w * c);
        }
        if (spp > 0) {
          s0 = s0 / float(spp);
          s1 = s1 / float(spp);
        }
        for (int c = 0; c < 3; ++c) {
          v[3 + 3 * l + c] = s0[c];
          v[3 + 3 * L + 3 * l + c] = s1[c];
        }
      }
      if (!cp.specular)  // the skip: every level holds the roughness-1 values
        for (int l = 0; l < L - 1; ++l)
          for (int c = 0; c < 3; ++c) {
            v[3 + 3 * l + c] = v[3 + 3 * (L - 1) + c];
            v[3 + 3 * L + 3 * l + c] = v[3 + 3 * L + 3 * (L - 1) + c];
          }
      rays_per_point[p] = nrays;
    }
  });
  uint64_t total = 0;
  for (auto n : rays_per_point) total += n;
  return total;
}

void TransportCache::set(size_t i, const float* values) {
  const int F = floats_per_pixel();
  if (data.size() < (i + 1) * F) data.resize(pixels.size() * F);
  for (int k = 0; k < F; ++k) data[i * F + k] = float_to_half(values[k]);
}

Vec3f TransportCache::get(size_t i, int off) const {
  const uint16_t* p = &data[i * floats_per_pixel() + off];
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
  c->rays = r.pod<uint64_t>();
  size_t n = c->pixels.size();
  if (c->object.size() != n || c->prim.size() != n || c->position.size() != n || c->cos_view.size() != n || c->sees_emitter.size() != n ||
      c->data.size() != n * size_t(c->floats_per_pixel()))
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
