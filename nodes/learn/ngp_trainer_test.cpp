// The NGP trainer on a synthetic toy (a textured plane seen by several "views" whose candidates
// carry per-segment affine errors, noise and outliers): whole-loss gradient vs finite
// differences, determinism, stress cases, and an end-to-end fit that beats the candidate mean.
#include "learn/ngp_trainer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <functional>
#include <optional>
#include <utility>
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
  c.learn_scalar_transforms = true;  // the published semantics: every group's transforms learn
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

// Footprint-averaged prediction (footprint_samples = F > 1): the gradient of the pixel loss
// through the mean of the F sub-rays' heads, with one masked sub-ray and one fully masked pixel.
TEST(NgpTrainer, FootprintGradientMatchesFiniteDifferences) {
  Toy toy;
  toy.views = 2;
  toy.W = 6;
  toy.H = 4;
  toy.K = 3;
  toy.build(17, 0.3f);
  NgpTrainConfig c = small_config();
  c.footprint_samples = 4;
  c.w_label = 0;  // stop-gradient soft labels: see WholeLossGradientMatchesFiniteDifferences
  NgpTrainer tr(toy.problem, c, *toy.init);
  Pcg32 rng(19, 3);
  for (float& p : tr.model().grid.params()) p = 0.5f * (rng.uniform() - 0.5f);
  for (float& p : tr.alignment().albedo) p += 0.05f * (rng.uniform() - 0.5f);
  for (float& p : tr.alignment().logits) p = rng.uniform() - 0.5f;
  tr.model().mlp.refresh_transposes();
  std::vector<TrainingRay> rays;
  for (const auto& p : toy.problem.pixels)
    for (int j = 0; j < 4; ++j) {
      const float u = float(p.pixel % toy.W) + 0.25f + 0.5f * float(j % 2);
      const float v = float(p.pixel / toy.W) + 0.25f + 0.5f * float(j / 2);
      rays.push_back({p.view, p.pixel, Toy::point(u, v, toy.W, toy.H), true});
    }
  rays[5].valid = false;                                // one sub-ray of pixel 1
  for (int j = 0; j < 4; ++j) rays[12 + j].valid = false;  // all of pixel 3
  NgpTrainer::Gradients g;
  const LossTerms l0 = tr.evaluate(rays.data(), rays.size(), 0.7f, 0.4f, &g);
  EXPECT_EQ(l0.rays, toy.problem.pixels.size() - 1);
  EXPECT_EQ(l0.masked, 5u);
  auto loss = [&] { return tr.evaluate(rays.data(), rays.size(), 0.7f, 0.4f, nullptr).total; };
  auto check = [&](std::vector<float>& params, const std::vector<float>& grad, size_t stride, bool mlp,
                   const char* what) {
    int checked = 0;
    for (size_t i = 0; i < params.size(); i += stride) {
      if (grad[i] == 0.0f && !mlp) continue;
      const float p0 = params[i], h = mlp ? 1e-3f : 1e-4f;
      params[i] = p0 + h;
      if (mlp) tr.model().mlp.refresh_transposes();
      const double lp = loss();
      params[i] = p0 - h;
      if (mlp) tr.model().mlp.refresh_transposes();
      const double lm = loss();
      params[i] = p0;
      if (mlp) tr.model().mlp.refresh_transposes();
      const double num = (lp - lm) / (2.0 * h);
      EXPECT_NEAR(grad[i], num, 3e-2 * std::fabs(num) + 2e-4) << what << " " << i;
      if (++checked > 200) break;
    }
    EXPECT_GT(checked, 20) << what;
  };
  check(tr.alignment().albedo, g.albedo, 1, false, "albedo");
  check(tr.alignment().logits, g.logits, 1, false, "logits");
  check(tr.model().mlp.params(), g.mlp, 11, true, "mlp");
  check(tr.model().grid.params(), g.grid, 3, false, "grid");
}

// F = 4 sub-rays at one point each give exactly the F = 1 loss at that point (the mean of equal
// heads is the head), so the footprint path reduces to docs/method.md §5.3's per-ray loss.
TEST(NgpTrainer, FootprintOfEqualSubRaysEqualsSingleRayLoss) {
  Toy toy;
  toy.build(21);
  NgpTrainConfig c1 = small_config(), c4 = small_config();
  c4.footprint_samples = 4;
  NgpTrainer a(toy.problem, c1, *toy.init), b(toy.problem, c4, *toy.init);
  const auto rays = toy.centre_rays();
  std::vector<TrainingRay> rays4;
  for (const auto& r : rays) rays4.insert(rays4.end(), 4, r);
  NgpTrainer::Gradients ga, gb;
  const LossTerms la = a.evaluate(rays.data(), rays.size(), 0.5f, 0.5f, &ga);
  const LossTerms lb = b.evaluate(rays4.data(), rays4.size(), 0.5f, 0.5f, &gb);
  EXPECT_EQ(la.rays, lb.rays);
  EXPECT_NEAR(la.total, lb.total, 1e-5 * std::fabs(la.total));
  for (size_t i = 0; i < ga.mlp.size(); i += 7) EXPECT_NEAR(ga.mlp[i], gb.mlp[i], 1e-4 * std::fabs(ga.mlp[i]) + 1e-7);
  for (size_t i = 0; i < ga.albedo.size(); ++i) EXPECT_NEAR(ga.albedo[i], gb.albedo[i], 1e-4 * std::fabs(ga.albedo[i]) + 1e-7);
  EXPECT_THROW(b.evaluate(rays4.data(), rays4.size() - 1, 0.5f, 0.5f, nullptr), std::invalid_argument);
}

// The sampler gets F stratified sub-pixel requests per pixel: one per quadrant for F = 4.
TEST(NgpTrainer, FootprintSamplesAreStratifiedInsideThePixel) {
  Toy toy;
  toy.build(23);
  std::vector<RayRequest> seen;
  auto inner = toy.problem.sampler;
  toy.problem.sampler = [&](const RayRequest* req, size_t n, RayHit* out) {
    seen.assign(req, req + n);
    inner(req, n, out);
  };
  NgpTrainConfig c = small_config();
  c.footprint_samples = 4;
  c.sort_batch = false;
  NgpTrainer tr(toy.problem, c, *toy.init);
  std::vector<TrainingRay> out;
  tr.sample_batch(toy.problem.pixels.data(), 10, 0, 0, out);
  ASSERT_EQ(out.size(), 40u);
  ASSERT_EQ(seen.size(), 40u);
  for (size_t i = 0; i < 10; ++i) {
    const auto& px = toy.problem.pixels[i];
    for (int j = 0; j < 4; ++j) {
      const RayRequest& q = seen[i * 4 + size_t(j)];
      EXPECT_EQ(q.pixel, px.pixel);
      EXPECT_EQ(out[i * 4 + size_t(j)].pixel, px.pixel);
      const float fu = q.u - float(px.pixel % uint32_t(toy.W)), fv = q.v - float(px.pixel / uint32_t(toy.W));
      EXPECT_GE(fu, 0.5f * float(j % 2));
      EXPECT_LE(fu, 0.5f * float(j % 2) + 0.5f);
      EXPECT_GE(fv, 0.5f * float(j / 2));
      EXPECT_LE(fv, 0.5f * float(j / 2) + 0.5f);
    }
  }
}

TEST(NgpTrainer, AlignmentLrRatioScalesOnlyTheAlignmentStep) {
  Toy toy;
  toy.build(3);
  NgpTrainConfig c = small_config();
  c.epochs = 1;
  c.batch = 1 << 20;  // one step: Adam's first update is lr * g / (|g| + eps), i.e. ~lr * sign(g)
  auto run = [&](float ratio) {
    NgpTrainConfig ci = c;
    ci.alignment_lr_ratio = ratio;
    auto tr = std::make_unique<NgpTrainer>(toy.problem, ci, *toy.init);
    tr->train();
    EXPECT_EQ(tr->steps_taken(), 1);
    return tr;
  };
  auto one = run(1.0f), two = run(2.0f), frozen = run(0.0f);
  // The field's step does not depend on the ratio.
  EXPECT_EQ(one->model().grid.params(), two->model().grid.params());
  EXPECT_EQ(one->model().mlp.params(), frozen->model().mlp.params());
  // Ratio 0 keeps the alignment; ratio 2 moves each parameter twice as far as ratio 1.
  EXPECT_EQ(frozen->alignment().albedo, toy.init->albedo);
  EXPECT_EQ(frozen->alignment().logits, toy.init->logits);
  int moved = 0;
  for (size_t i = 0; i < toy.init->albedo.size(); ++i) {
    const float d1 = one->alignment().albedo[i] - toy.init->albedo[i];
    const float d2 = two->alignment().albedo[i] - toy.init->albedo[i];
    if (std::fabs(d1) < 1e-6f) continue;
    ++moved;
    EXPECT_NEAR(d2, 2.0f * d1, 1e-3f * std::fabs(d1) + 1e-7f) << "albedo transform entry " << i;
  }
  EXPECT_GT(moved, 0);
}

TEST(NgpTrainer, FrozenTransformsKeepTheInitWhileTheLogitsLearn) {
  Toy toy;
  toy.build(3);
  NgpTrainConfig c = small_config();
  c.learn_transforms = false;
  NgpTrainer tr(toy.problem, c, *toy.init);
  tr.train();
  EXPECT_EQ(tr.alignment().albedo, toy.init->albedo);
  EXPECT_EQ(tr.alignment().roughness, toy.init->roughness);
  EXPECT_EQ(tr.alignment().metallic, toy.init->metallic);
  EXPECT_NE(tr.alignment().logits, toy.init->logits);
  // The regulariser acts on the transforms only: with them frozen its weight changes nothing.
  NgpTrainConfig c2 = c;
  c2.w_reg = 7.0f * c.w_reg + 1.0f;
  NgpTrainer tr2(toy.problem, c2, *toy.init);
  tr2.train();
  EXPECT_EQ(tr.model().grid.params(), tr2.model().grid.params());
  EXPECT_EQ(tr.alignment().logits, tr2.alignment().logits);
}

// learn_scalar_transforms false: the roughness and metallic transforms keep the init while the
// albedo's and the logits learn; a step's gradients do not depend on the flag, so after one step
// the albedo transforms equal those of the run that learns every group.
TEST(NgpTrainer, FrozenScalarTransformsKeepTheInitWhileTheAlbedoLearns) {
  Toy toy;
  toy.build(3);
  NgpTrainConfig c = small_config();
  c.learn_scalar_transforms = false;
  NgpTrainer tr(toy.problem, c, *toy.init);
  tr.train();
  EXPECT_EQ(tr.alignment().roughness, toy.init->roughness);
  EXPECT_EQ(tr.alignment().metallic, toy.init->metallic);
  EXPECT_NE(tr.alignment().albedo, toy.init->albedo);
  EXPECT_NE(tr.alignment().logits, toy.init->logits);

  c.epochs = 1;
  c.batch = 1 << 20;  // one step
  NgpTrainConfig all = c;
  all.learn_scalar_transforms = true;
  NgpTrainer one_frozen(toy.problem, c, *toy.init), one_learned(toy.problem, all, *toy.init);
  one_frozen.train();
  one_learned.train();
  ASSERT_EQ(one_frozen.steps_taken(), 1);
  EXPECT_EQ(one_frozen.alignment().albedo, one_learned.alignment().albedo);
  EXPECT_EQ(one_frozen.alignment().logits, one_learned.alignment().logits);
  EXPECT_NE(one_learned.alignment().roughness, toy.init->roughness);
  EXPECT_EQ(one_frozen.alignment().roughness, toy.init->roughness);
}

TEST(NgpTrainer, RegulariserPullsTowardIdentityOrTowardTheInit) {
  Toy toy;
  toy.build(3);
  Alignment init(*toy.init);
  for (size_t i = 0; i < init.albedo.size(); ++i) init.albedo[i] += (i % 12 == 0) ? 0.3f : ((i % 12 == 3) ? 0.1f : 0.0f);
  for (size_t i = 0; i < init.roughness.size(); i += 2) init.roughness[i] = 1.4f;
  NgpTrainConfig c = small_config();
  c.w_data = c.w_label = 0.0f;  // only the regulariser moves the transforms
  c.w_reg = 1.0f;
  NgpTrainer to_identity(toy.problem, c, init);
  to_identity.train();
  c.reg_to_init = true;
  NgpTrainer to_init(toy.problem, c, init);
  to_init.train();
  double moved_identity = 0, moved_init = 0, dist_identity = 0;
  for (size_t i = 0; i < init.albedo.size(); ++i) {
    const float ident = (i % 12 % 4 == i % 12 / 4) ? 1.0f : 0.0f;
    moved_identity += std::fabs(to_identity.alignment().albedo[i] - init.albedo[i]);
    moved_init += std::fabs(to_init.alignment().albedo[i] - init.albedo[i]);
    dist_identity += std::fabs(to_identity.alignment().albedo[i] - ident) - std::fabs(init.albedo[i] - ident);
  }
  EXPECT_GT(moved_identity, 1.0);    // pulled away from the init ...
  EXPECT_LT(dist_identity, -1.0);    // ... toward identity
  EXPECT_LT(moved_init, 1e-3);       // the init is the minimum: nothing moves
  for (size_t i = 0; i < init.roughness.size(); i += 2) {
    EXPECT_LT(to_identity.alignment().roughness[i], 1.4f);
    EXPECT_NEAR(to_init.alignment().roughness[i], 1.4f, 1e-4f);
  }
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

// The batch's Morton order: the radix sort against std::sort of (key, index) pairs, with
// repeated keys (ties keep index order), the invalid-ray key 0xffffffff and keys in every
// 11-bit digit.
TEST(NgpTrainer, StableOrderByKeyMatchesSortingKeyIndexPairs) {
  Pcg32 rng(9, 3);
  for (size_t n : {size_t(0), size_t(1), size_t(7), size_t(5000)}) {
    std::vector<uint32_t> keys(n);
    for (uint32_t& k : keys) {
      const uint32_t r = rng.next_u32();
      k = (r & 3) == 0 ? 0xffffffffu : (r & 3) == 1 ? (r >> 28) : r >> 2;
    }
    std::vector<std::pair<uint32_t, uint32_t>> pairs(n);
    for (size_t i = 0; i < n; ++i) pairs[i] = {keys[i], uint32_t(i)};
    std::sort(pairs.begin(), pairs.end());
    const std::vector<uint32_t> order = stable_order_by_key(keys);
    ASSERT_EQ(order.size(), n);
    for (size_t i = 0; i < n; ++i) ASSERT_EQ(order[i], pairs[i].second) << "n " << n << ", position " << i;
  }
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
