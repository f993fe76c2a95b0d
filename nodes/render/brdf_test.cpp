// BRDF (docs/method.md §10) against analytic properties: normalisation of D, sampler vs pdf,
// reciprocity, the white furnace, energy bounds, and finite values at the edges of the domain.
#include "render/brdf.h"

#include <gtest/gtest.h>

#include <vector>

#include "core/rng.h"

namespace iif {
namespace {

const Vec3f kN{0, 0, 1};

Vec3f dir_from(float cos_t, float phi) {
  float s = std::sqrt(std::max(0.0f, 1 - cos_t * cos_t));
  return {s * std::cos(phi), s * std::sin(phi), cos_t};
}

// 2 pi * integral_0^{pi/2} D(cos t) cos t sin t dt, substituted t = atan(alpha tan p) so that the
// grid follows the peak (its width is ~alpha), composite Simpson in p on [0, pi/2).
double integrate_D(float r, int n = 200000) {
  double a = double(r) * r;
  double h = (M_PI / 2) / n, sum = 0;
  for (int i = 0; i <= n; ++i) {
    double p = std::min(i * h, M_PI / 2 - 1e-12);
    double tp = std::tan(p);
    double t = std::atan(a * tp);
    double dt_dp = a * (1 + tp * tp) / (1 + a * a * tp * tp);
    double f = double(ggx_D_sin2(float(std::cos(t)), float(std::sin(t) * std::sin(t)), r)) * std::cos(t) *
               std::sin(t) * dt_dp;
    double w = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
    sum += w * f;
  }
  return 2 * M_PI * sum * h / 3;
}

TEST(Brdf, GgxDIsNormalised) {
  for (float r : {0.02f, 0.05f, 0.1f, 0.3f, 0.5f, 0.8f, 1.0f}) {
    EXPECT_NEAR(integrate_D(r), 1.0, 1e-4) << "r = " << r;
  }
  // From cos alone (float): the peak of r = 0.02 (width alpha = 4e-4 rad) spans only a few
  // float values of cos near 1, so that form is only checked from r = 0.1 on (docs/rendering.md).
  for (float r : {0.1f, 0.5f, 1.0f}) {
    double a = double(r) * r, h = (M_PI / 2) / 200000, sum = 0;
    for (int i = 0; i < 200000; ++i) {
      double p = (i + 0.5) * h, tp = std::tan(p), t = std::atan(a * tp);
      sum += double(ggx_D(float(std::cos(t)), r)) * std::cos(t) * std::sin(t) * a * (1 + tp * tp) / (1 + a * a * tp * tp);
    }
    EXPECT_NEAR(2 * M_PI * sum * h, 1.0, 2e-3) << "r = " << r;
  }
}

TEST(Brdf, RoughnessIsClampedToTheDocumentedRange) {
  EXPECT_EQ(ggx_D(0.9f, 0.0f), ggx_D(0.9f, 0.02f));
  EXPECT_EQ(ggx_D(0.9f, 5.0f), ggx_D(0.9f, 1.0f));
  EXPECT_EQ(smith_G1(0.3f, -1.0f), smith_G1(0.3f, 0.02f));
}

TEST(Brdf, MatchesTheClosedFormAtOnePoint) {
  // Independent evaluation of docs/method.md §10 in double precision.
  BrdfParams p{{0.7, 0.4, 0.2}, 0.45f, 0.3f};
  Vec3f wo = normalize(Vec3f(0.3f, -0.2f, 0.8f)), wi = normalize(Vec3f(-0.5f, 0.1f, 0.6f));
  Vec3f f = brdf_eval(p, kN, wo, wi);
  Vec3f h = normalize(wo + wi);
  double nl = wi.z, nv = wo.z, nh = h.z, vh = dot(wo, h);
  double a = 0.45 * 0.45, a2 = a * a;
  double D = a2 / (M_PI * std::pow(nh * nh * (a2 - 1) + 1, 2));
  double k = std::pow(1.45, 2) / 8;
  double G = nl / (nl * (1 - k) + k) * nv / (nv * (1 - k) + k);
  for (int c = 0; c < 3; ++c) {
    double alb = p.albedo[c], m = 0.3;
    double f0 = 0.04 * (1 - m) + alb * m;
    double F = f0 + (1 - f0) * std::pow(1 - vh, 5);
    double expect = alb * (1 - m) / M_PI + D * G * F / (4 * nl * nv);
    EXPECT_NEAR(f[c], expect, 1e-5 * expect) << c;
  }
}

TEST(Brdf, Reciprocity) {
  Pcg32 rng(3, 4);
  for (int i = 0; i < 2000; ++i) {
    BrdfParams p{{rng.uniform(), rng.uniform(), rng.uniform()}, 0.02f + rng.uniform(), rng.uniform()};
    Vec3f wo = dir_from(0.01f + 0.99f * rng.uniform(), 2 * kPi * rng.uniform());
    Vec3f wi = dir_from(0.01f + 0.99f * rng.uniform(), 2 * kPi * rng.uniform());
    Vec3f a = brdf_eval(p, kN, wo, wi), b = brdf_eval(p, kN, wi, wo);
    for (int c = 0; c < 3; ++c) ASSERT_NEAR(a[c], b[c], 1e-5f * std::max(1.0f, a[c])) << i;
  }
}

TEST(Brdf, FusedEvalPdfMatchesSeparateCalls) {
  Pcg32 rng(8, 8);
  for (int i = 0; i < 2000; ++i) {
    BrdfParams p{{rng.uniform(), rng.uniform(), rng.uniform()}, rng.uniform(), rng.uniform()};
    Vec3f wo = dir_from(2 * rng.uniform() - 0.2f, 2 * kPi * rng.uniform());
    Vec3f wi = dir_from(2 * rng.uniform() - 0.2f, 2 * kPi * rng.uniform());
    float pdf = -1;
    Vec3f f = brdf_eval_pdf(p, kN, wo, wi, pdf);
    ASSERT_EQ(f, brdf_eval(p, kN, wo, wi));
    ASSERT_NEAR(pdf, brdf_pdf(p, kN, wo, wi), 1e-6f * std::max(1.0f, pdf));
  }
}

TEST(Brdf, ZeroBelowTheHorizon) {
  BrdfParams p;
  Vec3f up = dir_from(0.5f, 0), down{0.3f, 0, -0.9f};
  EXPECT_EQ(max_component(brdf_eval(p, kN, up, normalize(down))), 0.0f);
  EXPECT_EQ(max_component(brdf_eval(p, kN, normalize(down), up)), 0.0f);
  EXPECT_EQ(brdf_pdf(p, kN, up, normalize(down)), 0.0f);
}

// Quadrature of g(wi) over the upper hemisphere, uniform in (cos theta, phi) (equal area cells).
template <class G>
double hemisphere_integral(G g, int nc = 400, int np = 400) {
  double sum = 0;
  for (int i = 0; i < nc; ++i)
    for (int j = 0; j < np; ++j) sum += g(dir_from((i + 0.5f) / nc, 2 * kPi * (j + 0.5f) / np));
  return sum * 2 * M_PI / (double(nc) * np);
}

TEST(Brdf, SampledDirectionsFollowThePdf) {
  // (a) The acceptance rate of brdf_sample equals the integral of brdf_pdf over the upper
  // hemisphere (GGX reflections may leave it), and (b) a histogram of accepted samples over
  // equal-area bins matches the pdf integrated over each bin (chi-square).
  const int nbc = 10, nbp = 16, N = 400000;
  for (float r : {0.3f, 0.6f, 1.0f}) {
    for (float cos_o : {0.9f, 0.4f}) {
      BrdfParams p{Vec3f(0.6f), r, 0.2f};
      Vec3f wo = dir_from(cos_o, 0.7f);
      std::vector<double> expect(nbc * nbp, 0.0);
      const int sub = 12;
      for (int bi = 0; bi < nbc; ++bi)
        for (int bj = 0; bj < nbp; ++bj) {
          double s = 0;
          for (int a = 0; a < sub; ++a)
            for (int b = 0; b < sub; ++b) {
              float c = (bi + (a + 0.5f) / sub) / nbc, ph = 2 * kPi * (bj + (b + 0.5f) / sub) / nbp;
              s += brdf_pdf(p, kN, wo, dir_from(c, ph));
            }
          expect[bi * nbp + bj] = s / (sub * sub) * (2 * M_PI / (nbc * nbp)) * N;
        }
      double total_pdf = 0;
      for (double e : expect) total_pdf += e / N;
      std::vector<double> count(nbc * nbp, 0.0);
      Pcg32 rng(11, 12);
      int accepted = 0;
      for (int i = 0; i < N; ++i) {
        BrdfSample s;
        if (!brdf_sample(p, kN, wo, rng.uniform(), rng.uniform(), rng.uniform(), s)) continue;
        ++accepted;
        ASSERT_NEAR(s.pdf, brdf_pdf(p, kN, wo, s.wi), 1e-4f * s.pdf);
        int bi = std::min(nbc - 1, int(s.wi.z * nbc));
        float phi = std::atan2(s.wi.y, s.wi.x);
        if (phi < 0) phi += 2 * kPi;
        int bj = std::min(nbp - 1, int(phi / (2 * kPi) * nbp));
        count[bi * nbp + bj] += 1;
      }
      double rate = double(accepted) / N;
      EXPECT_NEAR(rate, total_pdf, 4 * std::sqrt(rate * (1 - rate) / N) + 2e-3) << "r=" << r << " cos_o=" << cos_o;
      double chi2 = 0;
      int dof = 0;
      for (size_t k = 0; k < count.size(); ++k)
        if (expect[k] >= 20) {
          chi2 += (count[k] - expect[k]) * (count[k] - expect[k]) / expect[k];
          ++dof;
        }
      ASSERT_GT(dof, 50);
      // chi2 / dof ~ 1 +- sqrt(2/dof) for a correct sampler; quadrature error adds a little.
      EXPECT_LT(chi2 / dof, 1.6) << "r=" << r << " cos_o=" << cos_o;
    }
  }
}

TEST(Brdf, SampleWeightIsFCosOverPdf) {
  Pcg32 rng(5, 6);
  BrdfParams p{{0.8f, 0.5f, 0.3f}, 0.35f, 0.5f};
  Vec3f wo = dir_from(0.6f, 1.0f);
  for (int i = 0; i < 1000; ++i) {
    BrdfSample s;
    if (!brdf_sample(p, kN, wo, rng.uniform(), rng.uniform(), rng.uniform(), s)) continue;
    Vec3f f = brdf_eval(p, kN, wo, s.wi);
    for (int c = 0; c < 3; ++c) ASSERT_NEAR(s.weight[c], f[c] * s.wi.z / s.pdf, 1e-5f * (1 + s.weight[c]));
  }
}

// Directional albedo E(wo) = integral of f cos over wi, estimated with the BRDF's own sampler.
Vec3f directional_albedo(const BrdfParams& p, const Vec3f& wo, int n = 1 << 17) {
  Pcg32 rng(21, 22);
  double s[3] = {0, 0, 0};
  for (int i = 0; i < n; ++i) {
    BrdfSample b;
    // Stratify the lobe choice so that each lobe gets exactly half of the samples.
    if (!brdf_sample(p, kN, wo, rng.uniform(), rng.uniform(), (i & 1) ? 0.75f : 0.25f, b)) continue;
    for (int c = 0; c < 3; ++c) s[c] += b.weight[c];
  }
  return {float(s[0] / n), float(s[1] / n), float(s[2] / n)};
}

TEST(Brdf, WhiteFurnace) {
  // Diffuse part: with metallic 0 the specular term does not depend on the albedo, so
  // f(a = 1) - f(a = 0) is exactly the Lambert lobe; its cosine integral must be 1.
  BrdfParams white{Vec3f(1.0f), 0.5f, 0.0f}, black{Vec3f(0.0f), 0.5f, 0.0f};
  for (float cos_o : {1.0f, 0.7f, 0.2f}) {
    Vec3f wo = dir_from(cos_o, 0.3f);
    double I = hemisphere_integral([&](const Vec3f& wi) {
      return double(brdf_eval(white, kN, wo, wi).x - brdf_eval(black, kN, wo, wi).x) * wi.z;
    });
    EXPECT_NEAR(I, 1.0, 2e-4) << cos_o;
  }
  // A pure Lambert surface through the sampler (the MC weight of the cosine lobe is exact).
  for (float cos_o : {1.0f, 0.5f}) {
    Vec3f wo = dir_from(cos_o, 0.0f);
    Vec3f Ew = directional_albedo(white, wo), Eb = directional_albedo(black, wo);
    EXPECT_NEAR(Ew.x - Eb.x, 1.0, 0.01) << cos_o;
  }
}

TEST(Brdf, EnergyIsBoundedAcrossTheParameterGrid) {
  // What holds for docs/method.md §10 (docs/rendering.md, "Energy"): the specular lobe alone (a
  // white metal, F = 1) never reflects more than it receives, at any roughness and angle; the full
  // BRDF is at most kd + that; and with albedo <= 0.8 away from grazing the sum is <= 1. The
  // diffuse and specular lobes are not coupled, so a bright dielectric at grazing incidence
  // (Schlick F -> 1) can exceed 1: that is the model, not a bug, and the bound below says by how much.
  const float tol = 0.01f;  // Monte-Carlo error of 2^17 samples is well below this
  for (float r : {0.02f, 0.1f, 0.3f, 0.6f, 1.0f})
    for (float cos_o : {1.0f, 0.5f, 0.2f, 0.05f}) {
      Vec3f wo = dir_from(cos_o, 0.0f);
      float spec = directional_albedo(BrdfParams{Vec3f(1.0f), r, 1.0f}, wo).x;
      EXPECT_LE(spec, 1.0f + tol) << "white metal, r=" << r << " cos_o=" << cos_o;
      EXPECT_GT(spec, 0.0f);
      for (float m : {0.0f, 0.5f})
        for (float a : {0.3f, 0.8f, 1.0f}) {
          float E = directional_albedo(BrdfParams{Vec3f(a), r, m}, wo).x;
          EXPECT_LE(E, a * (1 - m) + spec + tol) << "r=" << r << " m=" << m << " a=" << a << " cos_o=" << cos_o;
          EXPECT_GE(E, a * (1 - m) - tol);
          if (a <= 0.8f && cos_o >= 0.5f) {
            EXPECT_LE(E, 1.0f + tol) << "r=" << r << " m=" << m << " cos_o=" << cos_o;
          }
        }
    }
}

TEST(Brdf, FiniteAtGrazingAnglesAndMinimumRoughness) {
  for (float r : {0.0f, 0.02f, 0.5f, 1.0f})
    for (float co : {1e-7f, 1e-4f, 0.01f, 0.5f, 1.0f})
      for (float ci : {1e-7f, 1e-4f, 0.01f, 0.5f, 1.0f})
        for (float phi : {0.0f, 1.0f, kPi}) {
          BrdfParams p{Vec3f(0.9f), r, 0.5f};
          Vec3f wo = dir_from(co, 0), wi = dir_from(ci, phi);
          Vec3f f = brdf_eval(p, kN, wo, wi);
          float pdf = brdf_pdf(p, kN, wo, wi);
          ASSERT_TRUE(is_finite(f)) << r << " " << co << " " << ci;
          ASSERT_TRUE(std::isfinite(pdf));
          ASSERT_GE(f.x, 0.0f);
          ASSERT_GE(pdf, 0.0f);
        }
  // The mirror direction at r = 0.02: the peak itself is large but finite.
  BrdfParams mirror{Vec3f(1.0f), 0.02f, 1.0f};
  Vec3f wo = dir_from(0.6f, 0.0f), wi = {-wo.x, -wo.y, wo.z};
  Vec3f f = brdf_eval(mirror, kN, wo, wi);
  EXPECT_TRUE(is_finite(f));
  EXPECT_GT(f.x, 1e4f);
  Pcg32 rng(1, 2);
  for (int i = 0; i < 20000; ++i) {
    BrdfSample s;
    Vec3f w = dir_from(i % 2 ? 1e-4f : 0.8f, 0.0f);
    if (brdf_sample(mirror, kN, w, rng.uniform(), rng.uniform(), rng.uniform(), s)) {
      ASSERT_TRUE(is_finite(s.weight));
      ASSERT_TRUE(std::isfinite(s.pdf));
      ASSERT_GT(s.pdf, 0.0f);
    }
  }
}

TEST(Brdf, PowerHeuristic) {
  EXPECT_FLOAT_EQ(power_heuristic(1, 1), 0.5f);
  EXPECT_FLOAT_EQ(power_heuristic(3, 1), 0.9f);
  EXPECT_FLOAT_EQ(power_heuristic(3, 1) + power_heuristic(1, 3), 1.0f);
  EXPECT_EQ(power_heuristic(0, 0), 0.0f);
  EXPECT_EQ(power_heuristic(2, 0), 1.0f);
}

TEST(Brdf, CosineSamplerDensity) {
  // Mean of cos(theta) under pdf cos/pi is 2/3.
  Pcg32 rng(9, 9);
  double s = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) s += sample_cosine_hemisphere(rng.uniform(), rng.uniform()).z;
  EXPECT_NEAR(s / n, 2.0 / 3.0, 3e-3);
}

}  // namespace
}  // namespace iif
