#include "ipt/parameter_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

#include "core/rng.h"
#include "ipt/parameter_fit_testdata.h"

using namespace iif;
using namespace iif::ipt;

namespace {

using testdata::make_fit_data;
using testdata::render_observations;

FitParams perturbed(size_t objects, uint64_t seed, const MonotoneCrf& crf) {
  FitParams p = FitParams::identity(objects, crf);
  Pcg32 rng(seed, 5);
  for (auto& x : p.object) x += 0.1 * (rng.uniform() - 0.5);
  return p;
}

}  // namespace

TEST(ParameterFit, GradientMatchesFiniteDifferences) {
  FitData d = make_fit_data(300, 3, 1);
  MonotoneCrf crf = MonotoneCrf::gamma(2.2f, 8);
  FitParams truth = perturbed(3, 2, crf);
  render_observations(d, truth, true);
  FitParams p = perturbed(3, 3, MonotoneCrf::gamma(2.0f, 8));
  for (auto& o : d.observed) o = o * 1.02f;  // also exercise the 0.9 clamp region
  std::vector<uint32_t> batch(d.size());
  std::iota(batch.begin(), batch.end(), 0u);
  FitOptions o;
  const std::vector<double> crf0 = MonotoneCrf::gamma(2.2f, 8).params();
  std::vector<double> go, gc;
  fit_loss(d, p, crf0, batch, o, &go, &gc);
  const double h = 1e-6;
  for (size_t k = 0; k < p.object.size(); ++k) {
    FitParams a = p, b = p;
    a.object[k] += h;
    b.object[k] -= h;
    double fd = (fit_loss(d, a, crf0, batch, o, nullptr, nullptr).total() -
                 fit_loss(d, b, crf0, batch, o, nullptr, nullptr).total()) / (2 * h);
    EXPECT_NEAR(go[k], fd, 1e-5 + 1e-3 * std::abs(fd)) << "object param " << k;
  }
  for (size_t k = 0; k < gc.size(); ++k) {
    auto ua = p.crf.params(), ub = ua;
    ua[k] += h;
    ub[k] -= h;
    FitParams a = p, b = p;
    a.crf.set_params(ua);
    b.crf.set_params(ub);
    double fd = (fit_loss(d, a, crf0, batch, o, nullptr, nullptr).total() -
                 fit_loss(d, b, crf0, batch, o, nullptr, nullptr).total()) / (2 * h);
    EXPECT_NEAR(gc[k], fd, 1e-5 + 1e-3 * std::abs(fd)) << "crf param " << k;
  }
}

TEST(ParameterFit, RecoversTransformsAndReducesLoss) {
  FitData d = make_fit_data(20000, 2, 4);
  MonotoneCrf crf = MonotoneCrf::gamma(2.2f);
  FitParams truth = FitParams::identity(2, crf);
  truth.object[0] = 0.8;   // object 0: albedo red channel scaled
  truth.object[12] = 0.7;  // roughness scaled
  truth.object[16 + 15] = -0.2;  // object 1: metallic offset
  render_observations(d, truth, true);
  FitOptions o;
  o.fit_crf = false;
  o.optimizer = "adam";
  o.learning_rate = 0.01;
  o.epochs = 3;
  o.batch = 4096;
  o.steps_per_epoch = 200;
  o.w_roughness = o.w_metallic = 0;
  FitReport rep;
  FitParams fit = fit_parameters(d, FitParams::identity(2, crf), o, rep);
  EXPECT_LT(rep.final.data, 0.02 * rep.initial.data);
  EXPECT_NEAR(fit.object[0], 0.8, 0.05);
  EXPECT_NEAR(fit.object[12] * 0.5 + fit.object[13], 0.7 * 0.5, 0.05);  // r at r0 = 0.5
  EXPECT_NEAR(fit.object[16 + 14] * 0.4 + fit.object[16 + 15], 0.4 - 0.2, 0.05);
}

TEST(ParameterFit, PublishedSgdScheduleDecreasesLoss) {
  FitData d = make_fit_data(20000, 2, 8);
  MonotoneCrf crf = MonotoneCrf::gamma(2.2f);
  FitParams truth = FitParams::identity(2, crf);
  truth.object[0] = truth.object[4] = truth.object[8] = 0.8;  // a global albedo scale
  render_observations(d, truth, true);
  FitOptions o;  // SGD lr 10, 3 epochs, batch 32768, x0.2
  o.steps_per_epoch = 40;
  FitReport rep;
  FitParams p = fit_parameters(d, FitParams::identity(2, MonotoneCrf::gamma(2.2f)), o, rep);
  // The regularisers pull metallic to 0 and roughness to 1 (the random data has neither), so the
  // total falls while the albedo scale is found.
  EXPECT_LT(rep.final.total(), 0.3 * rep.initial.total());
  EXPECT_NEAR(p.object[0], 0.8, 0.06);
  EXPECT_EQ(rep.skipped_steps, 0);
}

// Stress: roughness 0.02 everywhere, a CRF with a flat and a saturated stretch, and an object
// without pixels: the fit stays finite and says what it could not determine.
TEST(ParameterFit, StressStaysFiniteAndReports) {
  FitData d = make_fit_data(5000, 3, 12, 0.02f);
  for (size_t i = 0; i < d.size(); ++i)
    if (d.object[i] == 2) d.object[i] = 0;  // object 2 has no pixels
  MonotoneCrf crf(16);
  std::vector<double> u(48, softplus_inverse(1e-8));  // nearly flat everywhere...
  for (int c = 0; c < 3; ++c) u[c * 16 + 10] = softplus_inverse(1.0);  // ... one steep step
  crf.set_params(u);
  FitParams truth = FitParams::identity(3, crf);
  render_observations(d, truth, true);
  for (size_t i = 0; i < d.size(); i += 3) d.observed[i] = Vec3f(1.0f);  // saturated pixels
  FitOptions o;
  o.steps_per_epoch = 20;
  o.batch = 2048;
  o.learning_rate = 1e3;  // provoke large steps
  FitReport rep;
  FitParams p = fit_parameters(d, FitParams::identity(3, MonotoneCrf::gamma(2.2f)), o, rep);
  for (double x : p.object) EXPECT_TRUE(std::isfinite(x));
  for (double x : p.crf.params()) EXPECT_TRUE(std::isfinite(x));
  EXPECT_TRUE(std::isfinite(rep.final.total()));
  auto w = diagnose_fit(d, p, o);
  bool empty_object = false;
  for (auto& s : w) empty_object |= s.find("object 2: no training pixels") != std::string::npos;
  EXPECT_TRUE(empty_object);
}

TEST(ParameterFit, DiagnosesGrazingAndDarkObjects) {
  FitData d = make_fit_data(600, 3, 13);
  for (size_t i = 0; i < d.size(); ++i)
    if (d.object[i] == 1) d.D[i] = Vec3f(0);
  for (size_t i = 0; i < d.size() * 6; ++i)
    if (d.object[i / 6] == 1) d.S0[i] = d.S1[i] = Vec3f(0);
  std::vector<float> cosv{0.9f, 0.9f, 0.1f};
  auto w = diagnose_fit(d, FitParams::identity(3, MonotoneCrf()), FitOptions{}, &cosv);
  bool dark = false, grazing = false;
  for (auto& s : w) {
    dark |= s.find("object 1: receives almost no light") != std::string::npos;
    grazing |= s.find("object 2: seen only at grazing") != std::string::npos;
  }
  EXPECT_TRUE(dark);
  EXPECT_TRUE(grazing);
}

// HDR input: no camera response, plain radiance MSE; the transforms are still found.
TEST(ParameterFit, HdrNeedsNoCameraResponse) {
  FitData d = make_fit_data(8000, 2, 21);
  FitParams truth = FitParams::identity(2, MonotoneCrf());
  truth.object[0] = truth.object[4] = truth.object[8] = 0.7;
  render_observations(d, truth, false);
  FitOptions o;
  o.ldr = false;
  o.optimizer = "adam";
  o.learning_rate = 0.01;
  o.steps_per_epoch = 150;
  o.batch = 2048;
  o.w_roughness = o.w_metallic = 0;
  FitReport rep;
  FitParams p = fit_parameters(d, FitParams::identity(2, MonotoneCrf()), o, rep);
  EXPECT_LT(rep.final.data, 0.05 * rep.initial.data);
  EXPECT_EQ(rep.final.crf, 0.0);
  EXPECT_EQ(p.crf.params(), MonotoneCrf().params());  // untouched
  Vec3f a;
  float r, m;
  apply_object_transform(&p.object[0], Vec3f(0.5f), 0.5f, 0.3f, a, r, m);
  EXPECT_NEAR(a.x, 0.35f, 0.03f);  // 0.7 x grey 0.5
}
