// The NGP trainer on a synthetic toy (a textured plane seen by several "views" whose candidates
// carry per-segment affine errors, noise and outliers): whole-loss gradient vs finite
// differences, determinism, stress cases, and an end-to-end fit that beats the candidate mean.
#include "learn/ngp_trainer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <optional>
#include <vector>

#include "core/rng.h"

namespace iif {
namespace {

Vec3f truth_albedo(float x, float y) {
  return {0.2f + 0.6f * x, 0.3f + 0.4f * std::sin(6.0f * y) * 0.5f + 0.2f, 0.5f + 0.3f * (x - y)};
}

// A plane z = 0.5 over [0,1]^2; every view is a W x H grid over it; pixel x < W/2 is object 0,
// the rest object 1 (so segments = 2 per view).
struct Toy {
  int views = 4, W = 24, H = 24, K = 4;
  std::vector<std::vector<int32_t>> seg;
  std::vector<std::vector<uint8_t>> cand;
  NgpProblem problem;
  std::optional<Alignment> init;
  bool nan_positions = false;

  static Vec3f point(float u, float v, int W, int H) { return {u / float(W), v / float(H), 0.5f}; }

  void build(uint64_t seed, float noise = 0.03f, bool outlier = true) {
    Pcg32 rng(seed, 1);
    seg.assign(views, std::vector<int32_t>(W * H));
    cand.assign(views, std::vector<uint8_t>(size_t(K) * W * H * 5));
    problem = NgpProblem{};
    problem.K = K;
    for (int v = 0; v < views; ++v) {
      for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) seg[v][y * W + x] = 2 * v + (x >= W / 2 ? 1 : 0);
      for (int k = 0; k < K; ++k) {
        float gain[2][3], off[2][3];
        for (int o = 0; o < 2; ++o)
          for (int c = 0; c < 3; ++c) gain[o][c] = 1.0f + 0.3f * (rng.uniform() - 0.5f), off[o][c] = 0.1f * (rng.uniform() - 0.5f);
        const bool bad = outlier && k == K - 1;  // a hallucinating candidate
        for (int y = 0; y < H; ++y)
          for (int x = 0; x < W; ++x) {
            const int o = x >= W / 2;
            const Vec3f a = truth_albedo((x + 0.5f) / W, (y + 0.5f) / H);
            uint8_t* p = &cand[v][((size_t(k) * H + y) * W + x) * 5];
            for (int c = 0; c < 3; ++c) {
              float val = bad ? rng.uniform() : gain[o][c] * a[c] + off[o][c] + noise * (rng.uniform() - 0.5f);
              p[c] = uint8_t(std::lround(std::clamp(val, 0.0f, 1.0f) * 255.0f));
            }
            const float r = (o ? 0.7f : 0.3f) + (bad ? 0.25f : 0.0f) + noise * (rng.uniform() - 0.5f);
            const float m = (o ? 0.8f : 0.05f) + noise * (rng.uniform() - 0.5f);
            p[3] = uint8_t(std::lround(std::clamp(r, 0.0f, 1.0f) * 255.0f));
            p[4] = uint8_t(std::lround(std::clamp(m, 0.0f, 1.0f) * 255.0f));
          }
      }
    }
    for (int v = 0; v < views; ++v) problem.views.push_back({W, H, seg[v].data(), cand[v].data()});
    for (int v = 0; v < views; ++v) problem.segment_object.insert(problem.segment_object.end(), {0, 1});
    for (int v = 0; v < views; ++v)
      for (int i = 0; i < W * H; ++i) problem.pixels.push_back({uint32_t(v), uint32_t(i)});
    problem.cube = SceneCube::from_bounds(0.0f, 1.0f);
    const int Wc = W, Hc = H;
    problem.sampler = [this, Wc, Hc](const RayRequest* req, size_t n, RayHit* out) {
      for (size_t i = 0; i < n; ++i) {
        out[i].position = point(req[i].u, req[i].v, Wc, Hc);
        out[i].object = req[i].u >= Wc / 2 ? 1 : 0;
        out[i].valid = true;
        if (nan_positions && i % 5 == 0) out[i].position.x = std::nanf("");
      }
    };
    init.emplace(Alignment::identity(int(problem.num_segments()), K));
  }
  std::vector<TrainingRay> centre_rays() const {
    std::vector<TrainingRay> r;
    for (const auto& p : problem.pixels)
      r.push_back({p.view, p.pixel, point(p.pixel % W + 0.5f, float(p.pixel / W) + 0.5f, W, H), true});
    return r;
  }
};

NgpTrainConfig small_config() {
  NgpTrainConfig c;
  c.grid.levels = 8;
  c.grid.log2_table = 12;
  c.grid.base_resolution = 4;
  c.grid.per_level_scale = 1.5f;
  c.batch = 512;
  c.epochs = 2;
  c.slots = 3;
  return c;
}

// Predictions at pixel centres are finite and inside their ranges.
void expect_in_range(const NgpTrainer& tr, const Toy& toy) {
  std::vector<Vec3f> pts;
  for (const auto& r : toy.centre_rays()) pts.push_back(r.position);
  std::vector<PredictedLaplace> pred(pts.size());
  tr.model().predict(pts.data(), pts.size(), pred.data());
  for (const auto& p : pred)
    for (int c = 0; c < kChannels; ++c) {
      ASSERT_TRUE(std::isfinite(p.mu[c]) && std::isfinite(p.b[c]));
      ASSERT_GE(p.mu[c], c == 3 ? kRoughnessMin : 0.0f);
      ASSERT_LE(p.mu[c], 1.0f);
      ASSERT_GE(p.b[c], kScaleFloor);
    }
  for (float v : tr.alignment().albedo) ASSERT_TRUE(std::isfinite(v));
  for (float v : tr.alignment().logits) ASSERT_TRUE(std::isfinite(v));
}

TEST(NgpTrainer, WholeLossGradientMatchesFiniteDifferences) {
  Toy toy;
  toy.views = 2;
  toy.W = 6;
  toy.H = 4;
  toy.K = 3;
  toy.build(7, 0.3f);  // spread-out candidates: few median / clamp kinks within the FD step
  NgpTrainConfig c = small_config();
  NgpTrainer tr(toy.problem, c, *toy.init);
  Pcg32 rng(9, 9);
  // Move away from the symmetric init so that every term has a gradient.
  for (float& p : tr.model().grid.params()) p = 0.5f * (rng.uniform() - 0.5f);
  for (float& p : tr.alignment().albedo) p += 0.05f * (rng.uniform() - 0.5f);
  for (float& p : tr.alignment().roughness) p += 0.05f * (rng.uniform() - 0.5f);
  for (float& p : tr.alignment().metallic) p += 0.05f * (rng.uniform() - 0.5f);
  for (float& p : tr.alignment().logits) p = rng.uniform() - 0.5f;
  tr.model().mlp.refresh_transposes();
  auto rays = toy.centre_rays();
  rays[3].valid = false;  // a masked ray contributes nothing
  const float tl = 0.7f, te = 0.4f;
  NgpTrainer::Gradients g;
  const LossTerms l0 = tr.evaluate(rays.data(), rays.size(), tl, te, &g);
  EXPECT_EQ(l0.masked, 1u);
  EXPECT_GT(l0.data, 0);
  EXPECT_GT(l0.label, 0);
  EXPECT_GT(l0.reg, 0);
  auto loss = [&] { return tr.evaluate(rays.data(), rays.size(), tl, te, nullptr).total; };
  // The label loss's soft labels q are stop-gradient: finite differences of the total would see
  // q's dependence on x̄ and μ_pred, which the analytic gradient omits by design. So the logits
  // (which q does not depend on) are checked on the full loss, everything else with w_label = 0.
  auto check = [](std::vector<float>& params, const std::vector<float>& grad, const std::function<double()>& f,
                  const char* what) {
    for (size_t i = 0; i < params.size(); ++i) {
      const float p0 = params[i];
      const float h = 1e-4f;  // the median / clamp kinks of a 24-ray batch need a small step
      params[i] = p0 + h;
      const double lp = f();
      params[i] = p0 - h;
      const double lm = f();
      params[i] = p0;
      const double num = (lp - lm) / (2.0 * h);
      EXPECT_NEAR(grad[i], num, 3e-2 * std::fabs(num) + 2e-4) << what << " " << i;
    }
  };
  check(tr.alignment().logits, g.logits, loss, "logits");

  NgpTrainConfig c2 = c;
  c2.w_label = 0;
  NgpTrainer tr2(toy.problem, c2, tr.alignment());
  tr2.model() = tr.model();
  NgpTrainer::Gradients g2;
  tr2.evaluate(rays.data(), rays.size(), tl, te, &g2);
  auto loss2 = [&] { return tr2.evaluate(rays.data(), rays.size(), tl, te, nullptr).total; };
  check(tr2.alignment().albedo, g2.albedo, loss2, "albedo");
  check(tr2.alignment().roughness, g2.roughness, loss2, "roughness");
  check(tr2.alignment().metallic, g2.metallic, loss2, "metallic");
  check(tr2.alignment().logits, g2.logits, loss2, "logits (no label)");
  for (size_t i = 0; i < tr2.model().mlp.num_params(); i += 11) {
    auto& P = tr2.model().mlp.params();
    const float p0 = P[i];
    P[i] = p0 + 1e-3f;
    tr2.model().mlp.refresh_transposes();
    const double lp = loss2();
    P[i] = p0 - 1e-3f;
    tr2.model().mlp.refresh_transposes();
    const double lm = loss2();
    P[i] = p0;
    tr2.model().mlp.refresh_transposes();
    const double num = (lp - lm) / 2e-3;
    EXPECT_NEAR(g2.mlp[i], num, 3e-2 * std::fabs(num) + 2e-4) << "mlp " << i;
  }
  int grid_checked = 0;
  for (size_t i = 0; i < g2.grid.size(); ++i) {
    if (g2.grid[i] == 0.0f || (i % 3) != 0) continue;
    auto& P = tr2.model().grid.params();
    const float p0 = P[i];
    P[i] = p0 + 1e-3f;
    const double lp = loss2();
    P[i] = p0 - 1e-3f;
    const double lm = loss2();
    P[i] = p0;
    const double num = (lp - lm) / 2e-3;
    EXPECT_NEAR(g2.grid[i], num, 3e-2 * std::fabs(num) + 2e-4) << "grid " << i;
    if (++grid_checked > 300) break;
  }
  EXPECT_GT(grid_checked, 50);
}

TEST(NgpTrainer, DeterministicForFixedSeedAndSlots) {
  Toy toy;
  toy.build(3);
  NgpTrainConfig c = small_config();
  NgpTrainer a(toy.problem, c, *toy.init), b(toy.problem, c, *toy.init);
  a.train();
  b.train();
  EXPECT_EQ(a.model().grid.params(), b.model().grid.params());
  EXPECT_EQ(a.model().mlp.params(), b.model().mlp.params());
  EXPECT_EQ(a.alignment().albedo, b.alignment().albedo);
  EXPECT_EQ(a.alignment().logits, b.alignment().logits);
  EXPECT_EQ(a.steps_taken(), 2 * int64_t((4 * 24 * 24 + 511) / 512));
}

TEST(NgpTrainer, ScheduleHalvesLrAndAnnealsTemperatureToTheFloor) {
  NgpTrainConfig c;
  EXPECT_FLOAT_EQ(NgpTrainer::learning_rate(c, 0), 1e-2f);
  EXPECT_FLOAT_EQ(NgpTrainer::learning_rate(c, 1), 1e-2f);
  EXPECT_FLOAT_EQ(NgpTrainer::learning_rate(c, 2), 5e-3f);
  EXPECT_FLOAT_EQ(NgpTrainer::learning_rate(c, 9), 1e-2f / 16);
  EXPECT_FLOAT_EQ(NgpTrainer::temperature(c, 1.0f, 99), 1.0f);
  EXPECT_FLOAT_EQ(NgpTrainer::temperature(c, 1.0f, 100), 0.85f);
  EXPECT_FLOAT_EQ(NgpTrainer::temperature(c, 1.0f, 250), 0.85f * 0.85f);
  EXPECT_FLOAT_EQ(NgpTrainer::temperature(c, 1.0f, 1000000), c.tau_floor);
}

// Mean absolute albedo error of a per-pixel estimate against the truth, over all pixel centres.
double albedo_error(const Toy& toy, const std::vector<Vec3f>& est) {
  double e = 0;
  size_t n = 0;
  for (size_t i = 0; i < toy.problem.pixels.size(); ++i) {
    const auto& p = toy.problem.pixels[i];
    const Vec3f a = truth_albedo((p.pixel % toy.W + 0.5f) / toy.W, (p.pixel / toy.W + 0.5f) / toy.H);
    for (int c = 0; c < 3; ++c) e += std::fabs(est[i][c] - a[c]);
    n += 3;
  }
  return e / double(n);
}

TEST(NgpTrainer, EndToEndFitBeatsTheCandidateMean) {
  Toy toy;
  toy.views = 6;
  toy.build(11);
  NgpTrainConfig c = small_config();
  // The published schedule scaled to a toy of 3456 pixels: more epochs of small batches so that
  // the field sees a few hundred steps, the lr halving and the annealing stretched to match.
  c.epochs = 24;
  c.batch = 256;
  c.lr = 3e-2f;
  c.lr_halving_epochs = 6;
  c.tau_interval = 20;
  NgpTrainer tr(toy.problem, c, *toy.init);
  std::vector<double> losses;
  tr.train([&](const EpochReport& r) { losses.push_back(r.loss.total); });
  EXPECT_LT(losses.back(), losses.front());
  std::vector<Vec3f> mean, fused;
  std::vector<Vec3f> pts;
  for (const auto& r : toy.centre_rays()) pts.push_back(r.position);
  std::vector<PredictedLaplace> pred(pts.size());
  tr.model().predict(pts.data(), pts.size(), pred.data());
  for (size_t i = 0; i < pts.size(); ++i) {
    const auto& p = toy.problem.pixels[i];
    Vec3f m(0.0f);
    for (int k = 0; k < toy.K; ++k)
      for (int ch = 0; ch < 3; ++ch)
        m[ch] += toy.cand[p.view][(size_t(k) * toy.W * toy.H + p.pixel) * 5 + ch] / 255.0f / toy.K;
    mean.push_back(m);
    fused.push_back({pred[i].mu[0], pred[i].mu[1], pred[i].mu[2]});
  }
  const double e_mean = albedo_error(toy, mean), e_fused = albedo_error(toy, fused);
  std::printf("albedo L1: candidate mean %.4f, fused %.4f\n", e_mean, e_fused);
  EXPECT_LT(e_fused, 0.5 * e_mean);
  expect_in_range(tr, toy);
}

TEST(NgpTrainerStress, IdenticalCandidatesZeroSpread) {
  Toy toy;
  toy.build(5, 0.0f, false);
  for (auto& v : toy.cand)  // every candidate equal to candidate 0
    for (int k = 1; k < toy.K; ++k)
      std::copy(v.begin(), v.begin() + toy.W * toy.H * 5, v.begin() + size_t(k) * toy.W * toy.H * 5);
  NgpTrainer tr(toy.problem, small_config(), *toy.init);
  tr.train();
  EXPECT_TRUE(std::isfinite(tr.last_epoch_loss().total));
  expect_in_range(tr, toy);
}

TEST(NgpTrainerStress, CandidatesAtZeroAndOne) {
  Toy toy;
  toy.build(6);
  for (auto& v : toy.cand)
    for (size_t i = 0; i < v.size(); ++i) v[i] = (i / 5) % 2 ? 255 : 0;
  NgpTrainer tr(toy.problem, small_config(), *toy.init);
  tr.train();
  EXPECT_TRUE(std::isfinite(tr.last_epoch_loss().total));
  expect_in_range(tr, toy);
}

TEST(NgpTrainerStress, NonFiniteTransformsAndPositionsAreSanitisedAndCounted) {
  Toy toy;
  toy.build(7);
  toy.nan_positions = true;
  toy.init->albedo[0] = std::nanf("");
  toy.init->roughness[3] = INFINITY;
  toy.init->logits[5] = -INFINITY;
  NgpTrainer tr(toy.problem, small_config(), *toy.init);
  EXPECT_EQ(tr.sanitised_parameters(), 3u);
  EXPECT_EQ(tr.alignment().albedo[0], 1.0f);
  EXPECT_EQ(tr.alignment().roughness[3], 0.0f);
  tr.train();
  EXPECT_GT(tr.masked_rays(), 0u);
  EXPECT_TRUE(std::isfinite(tr.last_epoch_loss().total));
  expect_in_range(tr, toy);
}

TEST(NgpTrainerStress, OnePixelObjectsObjectsInOneViewAndKEqualsOne) {
  Toy toy;
  toy.K = 1;
  toy.build(8);
  // Segment 1 of view 0 becomes a single pixel; object 1 is visible in view 0 only.
  for (int v = 0; v < toy.views; ++v)
    for (int i = 0; i < toy.W * toy.H; ++i)
      if (toy.seg[v][i] % 2 == 1) toy.seg[v][i] = (v == 0 && i == toy.W - 1) ? 1 : 2 * v;
  for (auto& o : toy.problem.segment_object) o = -1;  // hit object not checked
  NgpTrainer tr(toy.problem, small_config(), *toy.init);
  tr.train();
  EXPECT_TRUE(std::isfinite(tr.last_epoch_loss().total));
  EXPECT_NEAR(tr.last_epoch_loss().label, 0.0, 1e-6);  // K = 1: the assignment is certain
  expect_in_range(tr, toy);
}

TEST(NgpTrainerStress, TemperaturesAnnealedTo1e6) {
  Toy toy;
  toy.build(9);
  NgpTrainConfig c = small_config();
  c.tau_interval = 1;
  c.tau_decay = 0.1f;
  c.tau_floor = 1e-6f;
  NgpTrainer tr(toy.problem, c, *toy.init);
  tr.train();
  EXPECT_FLOAT_EQ(NgpTrainer::temperature(c, 1.0f, tr.steps_taken()), 1e-6f);
  EXPECT_TRUE(std::isfinite(tr.last_epoch_loss().total));
  expect_in_range(tr, toy);
}

TEST(NgpTrainerStress, ExtremeLearningRates) {
  for (float lr : {1e-9f, 10.0f, 1e3f}) {
    Toy toy;
    toy.build(10);
    NgpTrainConfig c = small_config();
    c.lr = lr;
    NgpTrainer tr(toy.problem, c, *toy.init);
    tr.train();
    EXPECT_TRUE(std::isfinite(tr.last_epoch_loss().total)) << lr;
    expect_in_range(tr, toy);
  }
}

TEST(NgpTrainerStress, LazyAdamTrainsToo) {
  Toy toy;
  toy.build(12);
  NgpTrainConfig c = small_config();
  c.lazy_grid_adam = true;
  NgpTrainer tr(toy.problem, c, *toy.init);
  tr.train();
  EXPECT_TRUE(std::isfinite(tr.last_epoch_loss().total));
  expect_in_range(tr, toy);
}

}  // namespace
}  // namespace iif
