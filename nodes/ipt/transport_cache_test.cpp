#include "ipt/transport_cache.h"

#include <gtest/gtest.h>

#include "core/rng.h"
#include "render/brdf.h"
#include "render/path_tracer.h"
#include "render/test_meshes.h"

using namespace iif;
using namespace iif::ipt;

namespace {

struct ConstantMaterial : MaterialSource {
  BrdfParams p;
  BrdfParams at(const Vec3f&, uint32_t, int32_t) const override { return p; }
};

std::vector<CachePoint> floor_points(const RayScene& rays, const Vec3f& eye, int n) {
  std::vector<CachePoint> pts;
  for (int i = 0; i < n; ++i) {
    Vec3f target{-2.0f + 4.0f * float(i) / float(n - 1), 1.5f, -0.5f + 0.5f * float(i % 3)};
    Ray r{eye, normalize(target - eye)};
    Hit h = rays.intersect(r);
    if (!h.valid) continue;
    CachePoint p;
    p.position = eye + r.dir * h.t;
    p.normal = dot(h.ng, r.dir) < 0 ? h.ng : -h.ng;
    p.wo = -r.dir;
    p.prim = int32_t(h.prim);
    pts.push_back(p);
  }
  return pts;
}

Vec3f compose(const float* v, int L, int level, const BrdfParams& b) {
  Vec3f kd = b.albedo * (1 - b.metallic), ks = Vec3f(0.04f * (1 - b.metallic)) + b.albedo * b.metallic;
  Vec3f D(v[0], v[1], v[2]), S0(v[3 + 3 * level], v[4 + 3 * level], v[5 + 3 * level]);
  Vec3f S1(v[3 + 3 * L + 3 * level], v[4 + 3 * L + 3 * level], v[5 + 3 * L + 3 * level]);
  Vec3f Le(v[3 + 6 * L], v[4 + 6 * L], v[5 + 6 * L]);
  return kd * D + ks * S0 + S1 + Le;
}

}  // namespace

// Uniform incident light c: D = c exactly, and kd D + ks S0 + S1 equals c times the BRDF's
// directional albedo, estimated independently with the shared BRDF's own sampling routine.
TEST(TransportCache, UniformLightMatchesBrdfAlbedo) {
  Mesh mesh = test_meshes::make_room(0);
  RayScene rays(mesh);
  EmitterGeometry em(mesh, {});
  std::vector<Vec3f> le;
  auto slf = SurfaceLightField::from_points({{0, 0, 0}}, {{0.7f, 0.7f, 0.7f}}, 1, Vec3f(-5), 10);
  IncidentLight li(rays, em, le, *slf);
  Vec3f eye{0.3f, -1.0f, -2.0f};
  auto pts = floor_points(rays, eye, 5);
  CacheOptions o;
  o.level_spp = std::vector<int>(6, 4096);
  std::vector<float> out;
  uint64_t nrays = integrate_cache(li, em, le, pts, o, rays.scene_epsilon(), out);
  EXPECT_GT(nrays, 0u);
  const int F = cache_floats(6);
  for (size_t p = 0; p < pts.size(); ++p) {
    EXPECT_NEAR(out[p * F], 0.7f, 1e-3f);  // the SLF stores half floats
    for (int l = 0; l < 6; l += 2) {
      BrdfParams b{Vec3f(0.8f, 0.5f, 0.2f), o.levels[l], 0.5f};
      Vec3f mine = compose(&out[p * F], 6, l, b);
      Pcg32 rng(9, p * 10 + l);
      Vec3f ref(0);
      const int N = 200000;
      for (int s = 0; s < N; ++s) {
        BrdfSample bs;
        if (brdf_sample(b, pts[p].normal, pts[p].wo, rng.uniform(), rng.uniform(), rng.uniform(), bs))
          ref += bs.weight * 0.7f;
      }
      ref = ref / float(N);
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(mine[c], ref[c], 0.02f * ref[c] + 1e-3f) << p << " level " << l;
    }
  }
}

// Emitters only (empty SLF): the composed cache equals the path tracer's direct light.
TEST(TransportCache, EmitterLightMatchesPathTracer) {
  Mesh mesh = test_meshes::make_room(2);
  RayScene rays(mesh);
  std::vector<uint32_t> tris;
  for (uint32_t i = 0; i < mesh.triangles.size(); ++i)
    if (mesh.object_id[i] == 1) tris.push_back(i);
  EmitterGeometry em(mesh, tris);
  std::vector<Vec3f> le(tris.size(), Vec3f(6, 5, 4));
  auto slf = SurfaceLightField::from_points({}, {}, 4, Vec3f(-4), 8);
  IncidentLight li(rays, em, le, *slf);
  Vec3f eye{0.3f, -1.0f, -2.0f};
  auto pts = floor_points(rays, eye, 4);
  CacheOptions o;
  o.diffuse_spp = 16384;
  o.level_spp = std::vector<int>(6, 16384);
  std::vector<float> out;
  integrate_cache(li, em, le, pts, o, rays.scene_epsilon(), out);
  const int F = cache_floats(6);
  Emitters e{tris, le};
  for (int l : {1, 3, 5}) {
    ConstantMaterial mat;
    mat.p = BrdfParams{Vec3f(0.6f, 0.5f, 0.3f), o.levels[l], 0.2f};
    PathTracer pt(rays, mat, e);
    PathTracerOptions opt;
    opt.spp = 1;
    opt.max_depth = 1;
    for (size_t p = 0; p < pts.size(); ++p) {
      Vec3f mine = compose(&out[p * F], 6, l, mat.p);
      Vec3f ref(0);
      const int N = 16384;
      for (int s = 0; s < N; ++s) ref += pt.radiance(Ray{eye, normalize(pts[p].position - eye)}, opt, p * N + s);
      ref = ref / float(N);
      for (int c = 0; c < 3; ++c)
        // Both are unbiased; the cache samples a small light by BRDF/cosine sampling alone, so its
        // noise at 16k samples is a few percent.
        EXPECT_NEAR(mine[c], ref[c], 0.1f * ref[c] + 2e-3f) << p << " level " << l << " ch " << c;
    }
  }
}

TEST(TransportCache, HalfStorageAndSerialisation) {
  TransportCache c;
  c.levels = {0.02f, 1.0f};
  c.pixels = {{0, 1, 2}, {1, 3, 4}};
  c.object = {0, 1};
  c.prim = {5, 6};
  c.position = {Vec3f(1), Vec3f(2)};
  c.cos_view = {0.5f, 0.9f};
  c.sees_emitter = {0, 1};
  c.object_specular = {1, 0};
  std::vector<float> v(cache_floats(2));
  for (size_t k = 0; k < v.size(); ++k) v[k] = 0.1f * float(k) + 0.01f;
  c.set(0, v.data());
  v[v.size() - 1] = 1e6f;  // beyond the half range: saturates, never inf
  c.set(1, v.data());
  EXPECT_NEAR(c.D(0).y, 0.11f, 1e-3f);
  EXPECT_NEAR(c.S1(0, 1).x, 0.1f * 12 + 0.01f, 2e-3f);
  EXPECT_FLOAT_EQ(c.Le(1).z, 65504.0f);
  Writer w;
  c.serialize(w);
  Reader r(w.buffer());
  auto d = TransportCache::deserialize(r);
  EXPECT_EQ(d->content_hash(), c.content_hash());
  EXPECT_EQ(d->S0(1, 0).x, c.S0(1, 0).x);
}
