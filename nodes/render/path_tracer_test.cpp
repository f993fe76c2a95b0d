// Path tracer against closed forms: the emitting furnace box, a plane under a uniform sky, a
// square emitter over a Lambert plane (Lambert's polygon formula), and agreement of the three
// light-sampling strategies; plus determinism across thread counts.
#include "render/path_tracer.h"

#include <gtest/gtest.h>
#include <cstdio>
#include <tbb/task_arena.h>

#include "render/test_meshes.h"

namespace iif {
namespace {

struct ConstantMaterial final : MaterialSource {
  BrdfParams p;
  explicit ConstantMaterial(BrdfParams q) : p(q) {}
  BrdfParams at(const Vec3f&, uint32_t, int32_t) const override { return p; }
};

struct Estimate {
  double mean = 0, stderr_ = 0;
};

// Mean and standard error of n independent path samples along one ray (each its own stream).
Estimate estimate(const PathTracer& pt, const Ray& ray, const PathTracerOptions& opt, int n, int channel = 0) {
  double s = 0, s2 = 0;
  for (int i = 0; i < n; ++i) {
    double v = pt.radiance(ray, opt, uint64_t(i))[channel];
    s += v;
    s2 += v * v;
  }
  double mean = s / n, var = std::max(0.0, s2 / n - mean * mean);
  return {mean, std::sqrt(var / n)};
}

Emitters all_triangles(const Mesh& m, Vec3f Le) {
  Emitters e;
  for (uint32_t i = 0; i < m.triangles.size(); ++i) {
    e.triangles.push_back(i);
    e.radiance.push_back(Le);
  }
  return e;
}

TEST(PathTracer, EmittingFurnaceBoxConvergesToLeOverOneMinusRho) {
  Mesh m;
  test_meshes::add_box(m, {-1, -1, -1}, {1, 1, 1}, 0);
  RayScene rs(m);
  const float rho = 0.5f, Le = 1.0f;
  ConstantMaterial mat(BrdfParams{Vec3f(rho), 0.5f, 0.0f, 0.0f});  // pure Lambert
  Emitters em = all_triangles(m, Vec3f(Le));
  PathTracer pt(rs, mat, em);
  PathTracerOptions opt;
  opt.max_depth = 40;  // rho^41 ~ 5e-13: truncation is far below the noise
  opt.rr_depth = 3;    // Russian roulette is unbiased
  const double expect = Le / (1 - rho);
  for (auto strategy : {PathTracerOptions::Strategy::Mis, PathTracerOptions::Strategy::NeeOnly,
                        PathTracerOptions::Strategy::BrdfOnly}) {
    opt.strategy = strategy;
    for (Ray ray : {Ray{{0, 0, 0}, {0, 0, 1}}, Ray{{0.5f, -0.7f, 0.2f}, normalize(Vec3f(1, 1, -0.3f))}}) {
      Estimate e = estimate(pt, ray, opt, 20000);
      std::printf("furnace box, strategy %d: %.4f +- %.4f (expect %.4f)\n", int(strategy), e.mean, e.stderr_, expect);
      EXPECT_NEAR(e.mean, expect, 4 * e.stderr_ + 1e-3) << "strategy " << int(strategy) << " stderr " << e.stderr_;
      EXPECT_LT(e.stderr_, 0.02);
    }
  }
  // A truncated path sums the geometric series: depth 2 gives Le (1 + rho + rho^2).
  opt.strategy = PathTracerOptions::Strategy::Mis;
  opt.max_depth = 2;
  opt.rr_depth = 100;
  Estimate e = estimate(pt, Ray{{0, 0, 0}, {1, 0, 0}}, opt, 20000);
  EXPECT_NEAR(e.mean, Le * (1 + rho + rho * rho), 4 * e.stderr_ + 1e-3);
}

TEST(PathTracer, LambertPlaneUnderUniformSky) {
  // Irradiance of a plane under a sky of radiance L is pi L, so it reflects albedo * L.
  Mesh m;
  test_meshes::add_quad(m, {-1000, -1000, 0}, {2000, 0, 0}, {0, 2000, 0}, 0);
  RayScene rs(m);
  Emitters none;
  for (float albedo : {1.0f, 0.4f}) {
    ConstantMaterial mat(BrdfParams{Vec3f(albedo), 0.5f, 0.0f, 0.0f});
    PathTracer pt(rs, mat, none);
    PathTracerOptions opt;
    opt.background = Vec3f(2.0f);
    opt.max_depth = 3;
    Ray ray{{0.1f, 0.2f, 3}, normalize(Vec3f(0.3f, -0.1f, -1))};
    Estimate e = estimate(pt, ray, opt, 20000);
    std::printf("sky plane, albedo %.1f: %.4f +- %.4f (expect %.4f)\n", albedo, e.mean, e.stderr_, 2.0 * albedo);
    EXPECT_NEAR(e.mean, 2.0 * albedo, 4 * e.stderr_ + 1e-3) << albedo;
    // A ray that misses sees the sky itself.
    EXPECT_FLOAT_EQ(pt.radiance(Ray{{0, 0, 1}, {0, 0, 1}}, opt, 0).x, 2.0f);
  }
}

// Irradiance at p (normal n) from a polygon of constant radiance Le: Lambert's formula
// E = Le/2 * sum_i angle(r_i, r_i+1) * n . normalize(r_i x r_i+1), r_i unit vectors to the vertices.
double polygon_irradiance(const std::vector<Vec3f>& poly, Vec3f p, Vec3f n, double Le) {
  double sum = 0;
  for (size_t i = 0; i < poly.size(); ++i) {
    Vec3f a = normalize(poly[i] - p), b = normalize(poly[(i + 1) % poly.size()] - p);
    double angle = std::acos(std::clamp(double(dot(a, b)), -1.0, 1.0));
    sum += angle * dot(n, normalize(cross(a, b)));
  }
  return 0.5 * Le * std::abs(sum);
}

TEST(PathTracer, SquareEmitterOverLambertPlaneMatchesLambertsFormula) {
  Mesh m;
  test_meshes::add_quad(m, {-50, -50, 0}, {100, 0, 0}, {0, 100, 0}, 0);                   // floor
  uint32_t light = test_meshes::add_quad(m, {-0.3f, -0.3f, 1}, {0.6f, 0, 0}, {0, 0.6f, 0}, 1);  // faces up
  RayScene rs(m);
  Emitters em;
  const float Le = 5.0f;
  em.triangles = {light, light + 1};  // double-sided: the floor sees its back
  em.radiance = {Vec3f(Le), Vec3f(Le)};
  const float rho = 0.7f;
  ConstantMaterial mat(BrdfParams{Vec3f(rho), 0.5f, 0.0f, 0.0f});
  PathTracer pt(rs, mat, em);
  PathTracerOptions opt;
  opt.max_depth = 1;  // direct light only: the closed form has no interreflection
  Vec3f target{0.4f, 0.1f, 0};
  Ray ray{{0.4f, -2.0f, 2.0f}, normalize(target - Vec3f(0.4f, -2.0f, 2.0f))};
  double E = polygon_irradiance({{-0.3f, -0.3f, 1}, {0.3f, -0.3f, 1}, {0.3f, 0.3f, 1}, {-0.3f, 0.3f, 1}}, target,
                                {0, 0, 1}, Le);
  double expect = rho / M_PI * E;
  for (auto strategy : {PathTracerOptions::Strategy::Mis, PathTracerOptions::Strategy::NeeOnly,
                        PathTracerOptions::Strategy::BrdfOnly}) {
    opt.strategy = strategy;
    Estimate e = estimate(pt, ray, opt, strategy == PathTracerOptions::Strategy::BrdfOnly ? 200000 : 20000);
    std::printf("square emitter, strategy %d: %.5f +- %.5f (Lambert's formula %.5f)\n", int(strategy), e.mean, e.stderr_,
                expect);
    EXPECT_NEAR(e.mean, expect, 4 * e.stderr_ + 1e-4 * expect) << "strategy " << int(strategy) << " stderr " << e.stderr_;
  }
}

TEST(PathTracer, StrategiesAgreeOnAGlossyScene) {
  // No closed form with the full BRDF (GGX, metallic), so NEE-only, BRDF-only and MIS must agree.
  Mesh m;
  test_meshes::add_quad(m, {-50, -50, 0}, {100, 0, 0}, {0, 100, 0}, 0);
  uint32_t light = test_meshes::add_quad(m, {-0.4f, -0.4f, 1.2f}, {0.8f, 0, 0}, {0, 0.8f, 0}, 1);
  test_meshes::add_box(m, {0.5f, -0.2f, 0}, {0.9f, 0.2f, 0.5f}, 2);  // casts a shadow, bounces light
  RayScene rs(m);
  Emitters em;
  em.triangles = {light, light + 1};
  em.radiance = {Vec3f(4.0f, 3.0f, 2.0f), Vec3f(4.0f, 3.0f, 2.0f)};
  ConstantMaterial mat(BrdfParams{Vec3f(0.6f, 0.5f, 0.4f), 0.35f, 0.4f});
  PathTracer pt(rs, mat, em);
  PathTracerOptions opt;
  opt.max_depth = 3;
  Ray ray{{-1.5f, -1.5f, 1.5f}, normalize(Vec3f(0.2f, 0.1f, 0) - Vec3f(-1.5f, -1.5f, 1.5f))};
  Estimate mis, nee, brdf;
  opt.strategy = PathTracerOptions::Strategy::Mis;
  mis = estimate(pt, ray, opt, 40000);
  opt.strategy = PathTracerOptions::Strategy::NeeOnly;
  nee = estimate(pt, ray, opt, 40000);
  opt.strategy = PathTracerOptions::Strategy::BrdfOnly;
  brdf = estimate(pt, ray, opt, 200000);
  std::printf("glossy scene: MIS %.4f +- %.4f, NEE %.4f +- %.4f, BRDF %.4f +- %.4f\n", mis.mean, mis.stderr_, nee.mean,
              nee.stderr_, brdf.mean, brdf.stderr_);
  EXPECT_GT(mis.mean, 0.05);
  EXPECT_NEAR(mis.mean, nee.mean, 4 * std::hypot(mis.stderr_, nee.stderr_));
  EXPECT_NEAR(mis.mean, brdf.mean, 4 * std::hypot(mis.stderr_, brdf.stderr_));
  // MIS should not be worse than the worse of the two (per sample, at equal counts).
  EXPECT_LT(mis.stderr_, std::max(nee.stderr_, brdf.stderr_ * std::sqrt(200000.0 / 40000.0)));
}

// test_meshes::make_room(4) lit by its ceiling panel, one glossy grey material everywhere.
struct LitRoom {
  Mesh mesh = test_meshes::make_room(4);
  RayScene rays{mesh};
  Emitters emitters{{12, 13}, {Vec3f(10.0f), Vec3f(10.0f)}};  // the ceiling panel
  ConstantMaterial material{BrdfParams{Vec3f(0.6f), 0.4f, 0.1f}};
  PathTracer tracer{rays, material, emitters};
  // From the front wall toward the back, w x h pixels.
  static Camera camera(int w, int h) { return test_meshes::look_at({0, 0.5f, -3.5f}, {0, 0.5f, 0}, {0, -1, 0}, w, h, 1.2f); }
};

TEST(PathTracer, DeterministicForASeedRegardlessOfThreads) {
  LitRoom room;
  const PathTracer& pt = room.tracer;
  const Camera cam = LitRoom::camera(37, 21);
  PathTracerOptions opt;
  opt.spp = 4;
  opt.seed = 42;
  RenderStats stats;
  Image a = pt.render(cam, opt, 3, &stats);
  Image b;
  tbb::task_arena one(1);
  one.execute([&] { b = pt.render(cam, opt, 3); });
  ASSERT_EQ(a.data.size(), size_t(37 * 21 * 3));
  EXPECT_EQ(a.data, b.data);
  EXPECT_GE(stats.closest_rays, uint64_t(37 * 21 * 4));
  EXPECT_GT(stats.shadow_rays, 0u);
  opt.seed = 43;
  Image c = pt.render(cam, opt, 3);
  EXPECT_NE(a.data, c.data);
  Image d = pt.render(cam, PathTracerOptions{opt.spp, opt.max_depth, opt.rr_depth, 42}, 4);  // another view index
  EXPECT_NE(a.data, d.data);
  double sum = 0;
  for (float v : a.data) {
    ASSERT_TRUE(std::isfinite(v));
    sum += v;
  }
  EXPECT_GT(sum, 0);
}

TEST(PathTracer, SobolSamplerIsUnbiasedAndLessNoisyThanRandom) {
  // A lit glossy room: every pixel's Sobol estimate converges to the same image as the random
  // one (unbiased), and at equal spp it lies closer to a converged reference.
  LitRoom room;
  const PathTracer& pt = room.tracer;
  const Camera cam = LitRoom::camera(24, 16);
  PathTracerOptions opt;
  opt.max_depth = 4;
  opt.spp = 4096;
  opt.seed = 1000;
  const Image reference = pt.render(cam, opt);
  opt.spp = 32;
  double mse_random = 0, mse_sobol = 0, sum_random = 0, sum_sobol = 0, sum_ref = 0;
  const int seeds = 8;
  for (int seed = 0; seed < seeds; ++seed) {
    opt.seed = uint64_t(seed);
    opt.sampler = PathTracerOptions::Sampler::Random;
    const Image r = pt.render(cam, opt);
    opt.sampler = PathTracerOptions::Sampler::Sobol;
    const Image s = pt.render(cam, opt);
    for (size_t i = 0; i < reference.data.size(); ++i) {
      mse_random += (r.data[i] - reference.data[i]) * (r.data[i] - reference.data[i]);
      mse_sobol += (s.data[i] - reference.data[i]) * (s.data[i] - reference.data[i]);
      sum_random += r.data[i];
      sum_sobol += s.data[i];
      sum_ref += reference.data[i];
    }
  }
  const double n = double(reference.data.size()) * seeds;
  std::printf("room at 32 spp: MSE random %.4e, sobol %.4e (ratio %.3f); mean random %.4f sobol %.4f ref %.4f\n",
              mse_random / n, mse_sobol / n, mse_sobol / mse_random, sum_random / n, sum_sobol / n, sum_ref / n);
  EXPECT_LT(mse_sobol, 0.8 * mse_random);
  // The image means: the per-pixel errors are independent across pixels and seeds, so the mean's
  // standard error is sqrt(MSE / n); both must sit within 4 of those from the reference.
  EXPECT_NEAR(sum_sobol / n, sum_ref / n, 4 * std::sqrt(mse_sobol / n / n) + 1e-3 * sum_ref / n);
  EXPECT_NEAR(sum_random / n, sum_ref / n, 4 * std::sqrt(mse_random / n / n) + 1e-3 * sum_ref / n);
  // Deterministic for a seed whatever the thread count, like the random sampler.
  opt.seed = 5;
  const Image a = pt.render(cam, opt);
  Image b;
  tbb::task_arena one(1);
  one.execute([&] { b = pt.render(cam, opt); });
  EXPECT_EQ(a.data, b.data);
}

TEST(PathTracer, RejectsInconsistentEmitters) {
  Mesh m;
  test_meshes::add_quad(m, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0);
  RayScene rs(m);
  ConstantMaterial mat(BrdfParams{});
  Emitters bad;
  bad.triangles = {0, 1};
  bad.radiance = {Vec3f(1.0f)};
  EXPECT_THROW(PathTracer(rs, mat, bad), std::invalid_argument);
  bad.radiance = {Vec3f(1.0f), Vec3f(1.0f)};
  bad.triangles = {0, 7};
  EXPECT_THROW(PathTracer(rs, mat, bad), std::invalid_argument);
}

}  // namespace
}  // namespace iif
