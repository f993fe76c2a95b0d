#include "ipt/transport_cache.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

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

// The test room (test_meshes::make_room(variant)) lit by its object 1: Le = (6, 5, 4) on every
// triangle of it.
struct LitRoom {
  Mesh mesh;
  RayScene rays;
  std::vector<uint32_t> tris;
  EmitterGeometry em;
  std::vector<Vec3f> le;

  explicit LitRoom(int variant)
      : mesh(test_meshes::make_room(variant)), rays(mesh), tris(object_triangles(mesh, 1)), em(mesh, tris), le(tris.size(), Vec3f(6, 5, 4)) {}

  static std::vector<uint32_t> object_triangles(const Mesh& m, int object) {
    std::vector<uint32_t> t;
    for (uint32_t i = 0; i < m.triangles.size(); ++i)
      if (m.object_id[i] == object) t.push_back(i);
    return t;
  }
};

// An SLF with structure, so that a wrong voxel shows: random radiance at the hits of 20000
// random rays inside the room (drawn from g); `points` gets those hits.
std::shared_ptr<SurfaceLightField> random_slf(const RayScene& rays, Pcg32& g, std::vector<Vec3f>* points = nullptr) {
  std::vector<Vec3f> sp, sr;
  for (int i = 0; i < 20000; ++i) {
    Vec3f o{g.uniform() * 4 - 2, g.uniform() * 2 - 1, g.uniform() * 6 - 3};
    Hit h = rays.intersect(Ray{o, normalize(Vec3f(g.normal(), g.normal(), g.normal()))});
    if (!h.valid) continue;
    sp.push_back(rays.hit_position(h));
    sr.push_back(Vec3f(g.uniform(), g.uniform(), g.uniform()));
  }
  Vec3f lo = rays.bounds_min();
  float size = max_component(rays.bounds_max() - lo) * 1.02f;
  if (points) *points = sp;
  return SurfaceLightField::from_points(sp, sr, 64, lo - Vec3f(0.01f * size), size);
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
  LitRoom room(2);
  const RayScene& rays = room.rays;
  auto slf = SurfaceLightField::from_points({}, {}, 4, Vec3f(-4), 8);
  IncidentLight li(rays, room.em, room.le, *slf);
  Vec3f eye{0.3f, -1.0f, -2.0f};
  auto pts = floor_points(rays, eye, 4);
  CacheOptions o;
  o.diffuse_spp = 16384;
  o.level_spp = std::vector<int>(6, 16384);
  std::vector<float> out;
  integrate_cache(li, room.em, room.le, pts, o, rays.scene_epsilon(), out);
  const int F = cache_floats(6);
  Emitters e{room.tris, room.le};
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
  EXPECT_FALSE(c.has_emitter_part());
  for (float& x : v) x *= 0.5f;
  c.set_emitter_part(0, v.data());
  c.set_emitter_part(1, v.data());
  EXPECT_TRUE(c.has_emitter_part());
  EXPECT_NEAR(c.D_emitters(0).y, 0.055f, 1e-3f);
  EXPECT_NEAR(c.S1_emitters(1, 1).x, 0.05f * 12 + 0.005f, 2e-3f);
  EXPECT_NEAR(c.D(0).y, 0.11f, 1e-3f);
  EXPECT_NEAR(c.S1(0, 1).x, 0.1f * 12 + 0.01f, 2e-3f);
  EXPECT_FLOAT_EQ(c.Le(1).z, 65504.0f);
  Writer w;
  c.serialize(w);
  Reader r(w.buffer());
  auto d = TransportCache::deserialize(r);
  EXPECT_EQ(d->content_hash(), c.content_hash());
  EXPECT_EQ(d->S0(1, 0).x, c.S0(1, 0).x);
  EXPECT_EQ(d->S0_emitters(1, 1).z, c.S0_emitters(1, 1).z);
}

TEST(TransportCache, FastCosSinMatchesLibm) {
  double worst = 0;
  for (int i = 0; i <= 1 << 16; ++i) {
    float u = std::min(float(i) / float(1 << 16), 0x1.fffffep-1f);
    float c, s;
    cos_sin_2pi_for_test(u, c, s);
    double phi = 2.0 * M_PI * double(u);
    worst = std::max({worst, std::abs(double(c) - std::cos(phi)), std::abs(double(s) - std::sin(phi))});
  }
  EXPECT_LT(worst, 1e-6);
}

// The inlined sampler against the shared BRDF's routines with the same random numbers: the
// same rays in the same order, the same weights (an independent implementation of the GGX weight).
TEST(TransportCache, SampleRaysMatchSharedBrdfSampling) {
  CacheOptions o;
  o.diffuse_spp = 64;
  o.level_spp = std::vector<int>(6, 64);
  Pcg32 g(5, 7);
  for (int t = 0; t < 40; ++t) {
    CachePoint cp;
    cp.normal = normalize(Vec3f(g.normal(), g.normal(), g.normal()));
    Vec3f w = normalize(Vec3f(g.normal(), g.normal(), g.normal()));
    if (dot(w, cp.normal) < 0) w = -w;
    if (t % 5 == 0) w = normalize(w - cp.normal * (dot(w, cp.normal) * 0.98f));  // grazing
    cp.wo = w;
    cp.specular = t % 7 != 3;
    std::vector<CacheSampleRay> mine(64 * 7);
    size_t n = cache_sample_rays(cp, uint64_t(t), o, mine.data());
    std::vector<CacheSampleRay> ref;
    Pcg32 rng(o.seed, uint64_t(t));
    Frame f(cp.normal);
    for (int s = 0; s < o.diffuse_spp; ++s) {
      float u1 = rng.uniform(), u2 = rng.uniform();
      ref.push_back({f.to_world(sample_cosine_hemisphere(u1, u2)), 1, 0, 0});
    }
    float nv = dot(cp.normal, cp.wo);
    for (int l = 0; l < 6; ++l) {
      if (!cp.specular && l != 5) continue;
      for (int s = 0; s < 64; ++s) {
        float u1 = rng.uniform(), u2 = rng.uniform();
        Vec3f h = f.to_world(sample_ggx_half(u1, u2, o.levels[l]));
        float vh = dot(cp.wo, h);
        Vec3f wi = h * (2 * vh) - cp.wo;
        float nl = dot(cp.normal, wi), nh = dot(cp.normal, h);
        if (vh <= 0 || nl <= 0 || nh <= 0) continue;
        float wt = smith_G1(nl, o.levels[l]) * smith_G1(nv, o.levels[l]) * vh / (nv * nh);
        float c = std::pow(1 - vh, 5.0f);
        ref.push_back({wi, wt * (1 - c), wt * c, 1 + l});
      }
    }
    // A sample right at the horizon may fall on either side: allow one in a few hundred.
    ASSERT_NEAR(double(n), double(ref.size()), 2.0) << t;
    size_t i = 0, j = 0, matched = 0;
    while (i < n && j < ref.size()) {
      if (length(mine[i].dir - ref[j].dir) > 1e-4f || mine[i].slot != ref[j].slot) {
        // Skip the one that only one side kept.
        if (i + 1 < n && length(mine[i + 1].dir - ref[j].dir) < 1e-4f) ++i;
        else ++j;
        continue;
      }
      EXPECT_NEAR(mine[i].w0, ref[j].w0, 1e-4f * std::max(1.0f, ref[j].w0));
      EXPECT_NEAR(mine[i].w1, ref[j].w1, 1e-4f * std::max(1.0f, ref[j].w1) + 1e-6f);
      ++matched, ++i, ++j;
    }
    EXPECT_GE(matched + 2, ref.size()) << t;
  }
}

// Batched tracing (16-wide packets, batched SLF lookups) gives the ray-by-ray values.
TEST(TransportCache, BatchedTraceMatchesRayByRay) {
  LitRoom room(4);
  const RayScene& rays = room.rays;
  Pcg32 g(3, 4);
  std::vector<Vec3f> sp;
  auto slf = random_slf(rays, g, &sp);
  IncidentLight li(rays, room.em, room.le, *slf);
  std::vector<Ray> rs;
  for (int i = 0; i < 1001; ++i)  // not a multiple of 16: a partial packet
    rs.push_back(Ray{Vec3f(g.uniform() - 0.5f, g.uniform() - 0.5f, g.uniform() - 0.5f),
                     normalize(Vec3f(g.normal(), g.normal(), g.normal()))});
  std::vector<Vec3f> batch(rs.size());
  Pcg32 unused(0, 0);
  EXPECT_EQ(li.trace(rs.data(), rs.size(), batch.data(), unused), 0u);
  int differ = 0, nonzero = 0;
  for (size_t i = 0; i < rs.size(); ++i) {
    Vec3f one = li(rs[i].origin, rs[i].dir);
    nonzero += max_component(one) > 0;
    differ += length(one - batch[i]) > 1e-6f;  // a hit exactly on a voxel face may round either way
  }
  EXPECT_GT(nonzero, 900);
  EXPECT_LE(differ, 3);
  // lookup_many is lookup, bit for bit.
  std::vector<Vec3f> q;
  for (int i = 0; i < 500; ++i) q.push_back(Vec3f(g.uniform() * 6 - 3, g.uniform() * 3 - 1.5f, g.uniform() * 8 - 4));
  for (size_t i = 0; i < 200; ++i) q.push_back(sp[i]);
  std::vector<Vec3f> many(q.size());
  slf->lookup_many(q.data(), q.size(), many.data());
  for (size_t i = 0; i < q.size(); ++i) {
    Vec3f one = slf->lookup(q[i]);
    EXPECT_EQ(one.x, many[i].x);
    EXPECT_EQ(one.y, many[i].y);
    EXPECT_EQ(one.z, many[i].z);
  }
}

// Alternation: Li path-traced through a glossy surface with depth 2 and an empty SLF is the
// emitters' light reflected once by that surface, which is the path tracer's direct light there
// (NEE + MIS: an independent estimator). Rough surfaces terminate into the SLF exactly as the
// first pass does.
TEST(TransportCache, PathContinuationMatchesPathTracerDirectLight) {
  LitRoom room(2);
  const RayScene& rays = room.rays;
  auto empty = SurfaceLightField::from_points({}, {}, 4, Vec3f(-4), 8);
  ConstantMaterial glossy;
  glossy.p = BrdfParams{Vec3f(0.7f, 0.5f, 0.3f), 0.35f, 0.6f};
  IncidentLight li(rays, room.em, room.le, *empty, PathContinuation{&glossy, 2, 0.6f});
  Emitters emitters{room.tris, room.le};  // PathTracer keeps a reference
  PathTracer pt(rays, glossy, emitters);
  PathTracerOptions opt;
  opt.max_depth = 1;
  Vec3f eye{0.3f, -1.0f, -2.0f};
  auto pts = floor_points(rays, eye, 4);
  const int N = 40000;
  for (size_t p = 0; p < pts.size(); ++p) {
    Ray r{eye, normalize(pts[p].position - eye)};
    std::vector<Ray> rs(N, r);
    std::vector<Vec3f> out(N);
    Pcg32 rng(11, p);
    uint64_t extra = li.trace(rs.data(), N, out.data(), rng);
    // Every path continues once (depth 2), but for BRDF samples below the horizon.
    EXPECT_LE(extra, uint64_t(N));
    EXPECT_GT(extra, uint64_t(N) * 9 / 10);
    Vec3f mine(0), ref(0);
    for (int s = 0; s < N; ++s) mine += out[s];
    for (int s = 0; s < N / 4; ++s) ref += pt.radiance(r, opt, p * N + s);
    mine = mine / float(N);
    ref = ref / float(N / 4);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(mine[c], ref[c], 0.06f * ref[c] + 2e-3f) << p << " ch " << c;
  }
  // Rough everywhere: the first pass's values, and no extra rays.
  ConstantMaterial rough;
  rough.p = BrdfParams{Vec3f(0.5f), 0.9f, 0.0f};
  Pcg32 g(1, 2);
  std::vector<Vec3f> sp, sr;
  for (int i = 0; i < 5000; ++i) {
    Hit h = rays.intersect(Ray{Vec3f(0), normalize(Vec3f(g.normal(), g.normal(), g.normal()))});
    if (h.valid) sp.push_back(rays.hit_position(h)), sr.push_back(Vec3f(g.uniform()));
  }
  auto slf = SurfaceLightField::from_points(sp, sr, 32, rays.bounds_min() - Vec3f(0.1f),
                                            max_component(rays.bounds_max() - rays.bounds_min()) + 0.2f);
  IncidentLight first(rays, room.em, room.le, *slf), second(rays, room.em, room.le, *slf, PathContinuation{&rough, 5, 0.6f});
  std::vector<Ray> rs;
  for (int i = 0; i < 300; ++i) rs.push_back(Ray{Vec3f(0.1f), normalize(Vec3f(g.normal(), g.normal(), g.normal()))});
  std::vector<Vec3f> a(rs.size()), b(rs.size());
  Pcg32 r1(0, 0), r2(0, 0);
  EXPECT_EQ(first.trace(rs.data(), rs.size(), a.data(), r1), 0u);
  EXPECT_EQ(second.trace(rs.data(), rs.size(), b.data(), r2), 0u);
  for (size_t i = 0; i < rs.size(); ++i) EXPECT_EQ(length(a[i] - b[i]), 0.0f);
}

// The SIMD samplers (SSE, 4 lanes; AVX2, 8 lanes, what cache_sample_rays runs where the CPU has
// it) are the scalar one, lanes at a time: bit-identical rays and weights.
TEST(TransportCache, SimdSamplerIsBitIdenticalToScalar) {
  CacheOptions o;
  o.diffuse_spp = 37;  // not multiples of 4 or 8: partial blocks
  o.level_spp = {5, 16, 1, 0, 22, 13};
  o.seed = 42;
  Pcg32 g(8, 9);
  std::vector<CacheSampleRay> a(200), b(200);
  for (int t = 0; t < 200; ++t) {
    CachePoint cp;
    cp.normal = normalize(Vec3f(g.normal(), g.normal(), g.normal()));
    cp.wo = normalize(Vec3f(g.normal(), g.normal(), g.normal()));  // half of them below the surface (nv <= 0)
    cp.specular = t % 3 != 0;
    size_t nb = cache_sample_rays_scalar(cp, uint64_t(t), o, b.data());
    // The dispatched sampler (AVX2 where the CPU has it) and the SSE one.
    for (int version = 0; version < 2; ++version) {
      size_t na = version == 0 ? cache_sample_rays(cp, uint64_t(t), o, a.data()) : cache_sample_rays_sse(cp, uint64_t(t), o, a.data());
      ASSERT_EQ(na, nb) << t << " version " << version;
      for (size_t i = 0; i < na; ++i) {
        EXPECT_EQ(a[i].slot, b[i].slot);
        EXPECT_EQ(a[i].dir.x, b[i].dir.x);
        EXPECT_EQ(a[i].dir.y, b[i].dir.y);
        EXPECT_EQ(a[i].dir.z, b[i].dir.z);
        EXPECT_EQ(a[i].w0, b[i].w0);
        EXPECT_EQ(a[i].w1, b[i].w1);
      }
    }
  }
}

// integrate_cache traces on its own scene (CacheRayScene: default build, no robust flag,
// incoherent packets) and probes the SLF in two phases: the same integrals as a reference that
// takes the same samples one ray at a time through the robust RayScene (IncidentLight's
// operator()) and sums them in the same order, up to a rare edge or voxel-face hit.
TEST(TransportCache, FastTraceGivesTheSameCacheAsRobustRayByRay) {
  LitRoom room(6);
  const RayScene& robust = room.rays;
  Pcg32 g(5, 6);
  auto slf = random_slf(robust, g);
  IncidentLight li(robust, room.em, room.le, *slf);
  auto pts = floor_points(robust, Vec3f(0.3f, -1.0f, -2.0f), 12);
  CacheOptions o;
  const float eps = robust.scene_epsilon();
  std::vector<float> fast;
  uint64_t nrays = integrate_cache(li, room.em, room.le, pts, o, eps, fast);
  const int L = int(o.levels.size()), F = cache_floats(L);
  std::vector<CacheSampleRay> smp(size_t(o.diffuse_spp) + 5 * 128 + 64);
  uint64_t ref_rays = 0;
  double diff = 0, sum = 0;
  for (size_t p = 0; p < pts.size(); ++p) {
    const size_t n = cache_sample_rays(pts[p], p, o, smp.data());
    ref_rays += n;
    const Vec3f origin = pts[p].position + pts[p].normal * eps;
    std::vector<Vec3f> acc(size_t(1 + 2 * L), Vec3f(0));  // D, S0 per level, S1 per level
    for (size_t i = 0; i < n; ++i) {
      Vec3f v = li(origin, smp[i].dir);
      if (smp[i].slot == 0) {
        acc[0] += v;
      } else {
        acc[size_t(smp[i].slot)] += v * smp[i].w0;
        acc[size_t(L + smp[i].slot)] += v * smp[i].w1;
      }
    }
    float ref[64];
    for (int c = 0; c < 3; ++c) {
      ref[c] = acc[0][c] / float(o.diffuse_spp);
      for (int l = 0; l < L; ++l) {
        ref[3 + 3 * l + c] = acc[size_t(1 + l)][c] / float(o.level_spp[l]);
        ref[3 + 3 * L + 3 * l + c] = acc[size_t(1 + L + l)][c] / float(o.level_spp[l]);
      }
    }
    for (int k = 0; k < F - 3; ++k) diff += std::abs(fast[p * F + k] - ref[k]), sum += std::abs(ref[k]);
  }
  EXPECT_EQ(nrays, ref_rays);
  EXPECT_GT(sum, 0);
  EXPECT_LT(diff / sum, 1e-4);  // bit-identical here (no hit on an edge or a voxel face)
}

// The emitters' part: with a structured SLF and glossy paths (emitters reached directly and
// after bounces), a cache built with every emitter's radiance times a per-channel gain g equals
// the cache plus (g - 1) times its emitters' part (the same rays and path decisions: the gain
// changes only what an emitter hit carries); with no SLF the emitters' part is all of it.
TEST(TransportCache, EmitterPartScalesWithTheEmittersRadiance) {
  LitRoom room(2);
  const RayScene& rays = room.rays;
  Pcg32 g(5, 6);
  auto slf = random_slf(rays, g);
  auto empty = SurfaceLightField::from_points({}, {}, 4, Vec3f(-4), 8);
  ConstantMaterial glossy;
  glossy.p = BrdfParams{Vec3f(0.7f, 0.5f, 0.3f), 0.3f, 0.4f};
  const Vec3f gain(1.4f, 0.9f, 0.5f);
  std::vector<Vec3f> scaled(room.le.size());
  for (size_t e = 0; e < scaled.size(); ++e) scaled[e] = room.le[e] * gain;
  IncidentLight li(rays, room.em, room.le, *slf, PathContinuation{&glossy, 3, 0.6f});
  IncidentLight li_scaled(rays, room.em, scaled, *slf, PathContinuation{&glossy, 3, 0.6f});
  IncidentLight li_no_slf(rays, room.em, room.le, *empty, PathContinuation{&glossy, 3, 0.6f});
  auto pts = floor_points(rays, Vec3f{0.3f, -1.0f, -2.0f}, 6);
  ASSERT_GE(pts.size(), 4u);
  CacheOptions o;
  o.diffuse_spp = 256;
  o.level_spp = std::vector<int>(6, 128);
  std::vector<float> out, part, out_scaled, out_no_slf, part_no_slf;
  uint64_t path_rays = 0;
  integrate_cache(li, room.em, room.le, pts, o, rays.scene_epsilon(), out, &path_rays, &part);
  EXPECT_GT(path_rays, 0u);  // some light arrives through glossy bounces
  integrate_cache(li_scaled, room.em, room.le, pts, o, rays.scene_epsilon(), out_scaled);
  integrate_cache(li_no_slf, room.em, room.le, pts, o, rays.scene_epsilon(), out_no_slf, nullptr, &part_no_slf);
  const int F = cache_floats(6);
  ASSERT_EQ(part.size(), out.size());
  double emitter_sum = 0, slf_sum = 0;
  for (size_t p = 0; p < pts.size(); ++p)
    for (int k = 0; k < F - 3; ++k) {  // Le is not incident light: its part stays 0
      const size_t i = p * F + k;
      const float expect = out[i] + (gain[k % 3] - 1) * part[i];
      EXPECT_NEAR(out_scaled[i], expect, 1e-4f * std::abs(expect) + 1e-6f) << "point " << p << " float " << k;
      EXPECT_NEAR(part_no_slf[i], out_no_slf[i], 1e-6f * std::abs(out_no_slf[i]));
      EXPECT_LE(part[i], out[i] + 1e-6f);
      emitter_sum += part[i];
      slf_sum += out[i] - part[i];
    }
  EXPECT_GT(emitter_sum, 0.0);  // both parts are there
  EXPECT_GT(slf_sum, 0.0);
}
