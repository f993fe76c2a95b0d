#include "ipt/fit_guard.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "ipt/parameter_fit_testdata.h"

using namespace iif;
using namespace iif::ipt;

namespace {

constexpr size_t kViews = 16;  // stride 8: views 4 and 12 are held out

// Pixels of 3 objects spread over kViews views; every object's true albedo is 0.8 x the fused one.
FitData room(size_t n, uint64_t seed) {
  FitData d = testdata::make_fit_data(n, 3, seed);
  for (size_t i = 0; i < n; ++i) d.view.push_back(uint32_t((i / 3) % kViews));
  return d;
}

FitParams truth_scale(size_t objects, double s) {
  FitParams p = FitParams::identity(objects, MonotoneCrf::gamma(2.2f));
  for (size_t o = 0; o < objects; ++o) p.object[o * kObjectParams] = p.object[o * kObjectParams + 4] = p.object[o * kObjectParams + 8] = s;
  return p;
}

// Renders the observations with light the cache lacks: at the pixels `where` selects, the true
// incident light (D, S0, S1) is `factor` x what the cache holds.
template <class Where>
void render_with_missing_light(FitData& d, const FitParams& truth, double factor, Where where) {
  FitData lit = d;
  const size_t L = d.levels.size();
  for (size_t i = 0; i < d.size(); ++i) {
    if (!where(i)) continue;
    lit.D[i] = lit.D[i] * float(factor);
    for (size_t l = 0; l < L; ++l) {
      lit.S0[i * L + l] = lit.S0[i * L + l] * float(factor);
      lit.S1[i * L + l] = lit.S1[i * L + l] * float(factor);
    }
  }
  testdata::render_observations(lit, truth, true);
  d.observed = lit.observed;
}

FitOptions quick_fit() {
  FitOptions o;
  o.fit_crf = false;
  o.optimizer = "adam";
  o.learning_rate = 0.01;
  o.batch = 4096;
  o.steps_per_epoch = 150;
  o.w_roughness = o.w_metallic = 0;
  return o;
}

bool is_identity(const FitParams& p, size_t object) {
  const FitParams id = FitParams::identity(p.object.size() / kObjectParams, p.crf);
  return std::equal(&p.object[object * kObjectParams], &p.object[(object + 1) * kObjectParams],
                    &id.object[object * kObjectParams]);
}

bool has_warning(const std::vector<std::string>& w, const std::string& part) {
  return std::any_of(w.begin(), w.end(), [&](const std::string& s) { return s.find(part) != std::string::npos; });
}

}  // namespace

TEST(FitGuard, SplitHoldsOutViewsDeterministically) {
  FitData d = room(6000, 1);
  HoldoutOptions o;
  HoldoutSplit a = split_holdout(d, o), b = split_holdout(d, o);
  EXPECT_EQ(a.train, b.train);
  EXPECT_EQ(a.held_out, b.held_out);
  EXPECT_EQ(a.train.size() + a.held_out.size(), d.size());
  for (uint32_t i : a.held_out) EXPECT_EQ(d.view[i] % 8, 4u);
  for (uint32_t i : a.train) EXPECT_NE(d.view[i] % 8, 4u);
  for (size_t ob = 0; ob < 3; ++ob) EXPECT_EQ(a.object_mode[ob], HoldoutMode::views);
  EXPECT_EQ(a.held_out.size(), d.size() / 8);  // 2 of 16 views
}

// An object with too few pixels in the held-out views, and a scene with too few views, fall back
// to a seeded 1-in-stride pixel subset.
TEST(FitGuard, SplitFallsBackToPixelSubsets) {
  FitData d = room(24000, 2);
  for (size_t i = 0; i < d.size(); ++i)
    if (d.object[i] == 2 && d.view[i] % 8 == 4) d.view[i] = 5;  // object 2 is never in a held-out view
  HoldoutOptions o;
  HoldoutSplit s = split_holdout(d, o);
  EXPECT_EQ(s.object_mode[0], HoldoutMode::views);
  EXPECT_EQ(s.object_mode[2], HoldoutMode::pixels);
  EXPECT_NEAR(double(s.object_held_out[2]) / 8000.0, 1.0 / 8, 0.02);  // 1 in 8, seeded
  HoldoutOptions other = o;
  other.seed = 7;
  EXPECT_NE(split_holdout(d, other).held_out, s.held_out);  // the seed picks the subset

  FitData few = room(3000, 3);
  for (auto& v : few.view) v %= 4;  // 4 views < 2 x stride
  HoldoutSplit f = split_holdout(few, o);
  for (size_t ob = 0; ob < 3; ++ob) EXPECT_EQ(f.object_mode[ob], HoldoutMode::pixels);
  EXPECT_NEAR(double(f.held_out.size()) / 3000.0, 1.0 / 8, 0.03);
  EXPECT_THROW(split_holdout(few, HoldoutOptions{1}), std::invalid_argument);
}

// The fit is given a cache that lacks a light reaching object 1 where the training views see it
// (a lamp the lighting solve missed lights that side; the held-out views see the other side, which
// the cache has right). Fitting pushes object 1's albedo up; the guard reverts object 1 and keeps
// the other objects' fits.
TEST(FitGuard, RevertsTheObjectWhoseLightIsMissing) {
  FitData d = room(24000, 4);
  const FitParams truth = truth_scale(3, 0.8);
  render_with_missing_light(d, truth, 1.5, [&](size_t i) { return d.object[i] == 1 && d.view[i] % 8 != 4; });
  const FitOptions fo = quick_fit();
  HoldoutSplit split = split_holdout(d, HoldoutOptions{});
  FitReport rep;
  FitParams fitted = fit_parameters(d, FitParams::identity(3, truth.crf), fo, rep, &split.train);
  ASSERT_GT(fitted.object[1 * kObjectParams], 1.05);  // premise: the fit brightened object 1
  ASSERT_NEAR(fitted.object[0], 0.8, 0.05);           // and found the others
  std::vector<ObjectVerdict> v;
  FitParams guarded = guard_fit(d, fitted, split, fo, HoldoutOptions{}, v);
  ASSERT_EQ(v.size(), 3u);
  EXPECT_FALSE(v[1].kept);
  EXPECT_GT(v[1].loss_fitted, v[1].loss_fused);
  EXPECT_TRUE(is_identity(guarded, 1));
  for (size_t ob : {0, 2}) {
    EXPECT_TRUE(v[ob].kept) << ob;
    EXPECT_LT(v[ob].loss_fitted, 0.2 * v[ob].loss_fused) << ob;
    EXPECT_EQ(v[ob].held_out_pixels, 1000u);
    EXPECT_TRUE(std::equal(&guarded.object[ob * kObjectParams], &guarded.object[(ob + 1) * kObjectParams],
                           &fitted.object[ob * kObjectParams]));
  }
}

TEST(FitGuard, KeepsEveryFitThatHelps) {
  FitData d = room(24000, 5);
  const FitParams truth = truth_scale(3, 0.8);
  testdata::render_observations(d, truth, true);
  const FitOptions fo = quick_fit();
  HoldoutSplit split = split_holdout(d, HoldoutOptions{});
  FitReport rep;
  FitParams fitted = fit_parameters(d, FitParams::identity(3, truth.crf), fo, rep, &split.train);
  std::vector<ObjectVerdict> v;
  FitParams guarded = guard_fit(d, fitted, split, fo, HoldoutOptions{}, v);
  for (size_t ob = 0; ob < 3; ++ob) EXPECT_TRUE(v[ob].kept) << ob;
  EXPECT_EQ(guarded.object, fitted.object);
  EXPECT_TRUE(plausibility_warnings(d, fitted, nullptr, {}, &v).empty());
}

// The limit of the held-out check: a light missing in every view is, for the cache, an albedo
// change that carries over to the held-out views, so the guard keeps it; the albedo leaving
// [0, 1] before the clamp is the warning that remains.
TEST(FitGuard, UniformMissingLightIsKeptButWarned) {
  FitData d = room(24000, 6);
  const FitParams truth = truth_scale(3, 0.8);
  render_with_missing_light(d, truth, 2.0, [&](size_t i) { return d.object[i] == 1; });
  const FitOptions fo = quick_fit();
  HoldoutSplit split = split_holdout(d, HoldoutOptions{});
  FitReport rep;
  FitParams fitted = fit_parameters(d, FitParams::identity(3, truth.crf), fo, rep, &split.train);
  std::vector<ObjectVerdict> v;
  guard_fit(d, fitted, split, fo, HoldoutOptions{}, v);
  EXPECT_TRUE(v[1].kept);
  auto w = plausibility_warnings(d, fitted, nullptr, {"wall", "floor", "table"}, &v);
  EXPECT_TRUE(has_warning(w, "object 1 (floor): the fitted albedo transform leaves [0, 1]"));
  EXPECT_FALSE(has_warning(w, "object 0"));
  EXPECT_FALSE(has_warning(w, "object 2"));
}

// The roughness group test: a roughness the data asks for stays; a roughness move that does not
// lower the held-out error (here: made by hand on top of the true transform) goes back to the
// fused value while the object's albedo fit stays; with the test off, or on an object whose r, m
// the fit does not move, nothing is tested.
TEST(FitGuard, RoughnessStaysOnlyWhereTheHeldOutViewsAskForIt) {
  FitData d = room(24000, 8);
  FitParams truth = truth_scale(3, 0.8);
  truth.object[0 * kObjectParams + 13] = 0.25;  // object 0 is rougher than its fused value
  testdata::render_observations(d, truth, true);
  const FitOptions fo = quick_fit();
  HoldoutSplit split = split_holdout(d, HoldoutOptions{});
  FitReport rep;
  FitParams fitted = fit_parameters(d, FitParams::identity(3, truth.crf), fo, rep, &split.train);
  ASSERT_GT(fitted.object[0 * kObjectParams + 12] * 0.5 + fitted.object[0 * kObjectParams + 13], 0.6);  // premise
  fitted.object[1 * kObjectParams + 13] += 0.3;  // a move object 1's pixels do not ask for
  std::vector<ObjectVerdict> v;
  FitParams guarded = guard_fit(d, fitted, split, fo, HoldoutOptions{}, v);
  for (size_t ob = 0; ob < 3; ++ob) {
    EXPECT_TRUE(v[ob].kept) << ob;
    EXPECT_TRUE(v[ob].roughness_tested) << ob;
    EXPECT_FALSE(v[ob].metallic_tested) << ob;  // off by default
  }
  EXPECT_TRUE(v[0].roughness_kept);
  EXPECT_LT(v[0].loss_final, 0.5 * v[0].loss_without_roughness);
  EXPECT_EQ(guarded.object[0 * kObjectParams + 13], fitted.object[0 * kObjectParams + 13]);
  EXPECT_FALSE(v[1].roughness_kept);
  EXPECT_EQ(guarded.object[1 * kObjectParams + 12], 1.0);
  EXPECT_EQ(guarded.object[1 * kObjectParams + 13], 0.0);
  EXPECT_EQ(guarded.object[1 * kObjectParams + 0], fitted.object[1 * kObjectParams + 0]);  // the albedo fit stays
  EXPECT_EQ(v[1].loss_final, v[1].loss_without_roughness);
  EXPECT_LT(v[1].loss_final, v[1].loss_fitted);
  // The plausibility warning about that move says what became of it.
  const CandidateSpread spread{{0.05f, 0.05f, 0.05f}, {0.05f, 0.05f, 0.05f}, {1, 1, 1}};
  auto w = plausibility_warnings(d, fitted, &spread, {"wall", "floor", "table"}, &v);
  EXPECT_TRUE(has_warning(w, "object 1 (floor): the fit moves its mean roughness by"));
  EXPECT_TRUE(has_warning(w, "(fit kept, its roughness set back to the fused values)"));

  HoldoutOptions off;
  off.guard_roughness = false;
  guard_fit(d, fitted, split, fo, off, v);
  for (size_t ob = 0; ob < 3; ++ob) EXPECT_FALSE(v[ob].roughness_tested) << ob;
  d.object_specular = {1, 0, 1};  // object 1's r, m frozen by the cache's diffuse skip
  guard_fit(d, fitted, split, fo, HoldoutOptions{}, v);
  EXPECT_TRUE(v[0].roughness_tested);
  EXPECT_FALSE(v[1].roughness_tested);
}

TEST(FitGuard, PlausibilityWarningsFireOnConstructedTransformsOnly) {
  FitData d = room(3000, 7);
  d.object_specular = {1, 1, 0};
  CandidateSpread spread{{0.1f, 0.1f, 0.1f}, {0.05f, 0.05f, 0.05f}, {1, 1, 1}};
  const std::vector<std::string> names{"wall", "floor", "table"};
  FitParams clean = FitParams::identity(3, MonotoneCrf::gamma(2.2f));
  EXPECT_TRUE(plausibility_warnings(d, clean, &spread, names).empty());
  // A change inside every spread, and an albedo that stays in range: still clean.
  FitParams small = clean;
  small.object[0] = 0.9, small.object[13] = 0.05, small.object[15] = 0.02;
  EXPECT_TRUE(plausibility_warnings(d, small, &spread, names).empty());

  FitParams bad = clean;
  bad.object[0] = 1.6;                       // object 0: red albedo up to 1.28 before the clamp
  bad.object[kObjectParams + 13] = 0.3;      // object 1: roughness + 0.3 (spread 0.1)
  bad.object[kObjectParams + 15] = -0.2;     // object 1: metallic - 0.2 (spread 0.05)
  bad.object[2 * kObjectParams + 13] = 0.5;  // object 2 is diffuse: the fit cannot move its roughness
  auto w = plausibility_warnings(d, bad, &spread, names);
  EXPECT_EQ(w.size(), 3u);
  EXPECT_TRUE(has_warning(w, "object 0 (wall): the fitted albedo transform leaves [0, 1]"));
  EXPECT_TRUE(has_warning(w, "object 1 (floor): the fit moves its mean roughness by"));
  EXPECT_TRUE(has_warning(w, "object 1 (floor): the fit moves its mean metallic by"));
  // Without candidate statistics only the albedo check runs.
  auto w2 = plausibility_warnings(d, bad, nullptr, names);
  EXPECT_EQ(w2.size(), 1u);
  // A wider spread accepts the same change.
  CandidateSpread wide{{0.5f, 0.5f, 0.5f}, {0.5f, 0.5f, 0.5f}, {1, 1, 1}};
  EXPECT_EQ(plausibility_warnings(d, bad, &wide, names).size(), 1u);
}

TEST(FitGuard, CandidateSpreadIsTheRangeOfTheCandidatesObjectMeans) {
  Candidates c;
  c.K = 3;
  c.views.resize(2);
  for (auto& v : c.views) {
    v.width = 2, v.height = 2;
    v.data.assign(size_t(c.K) * 4 * kCandidateChannels, 0);
  }
  Segments s;
  s.segments = {{0, 0, 3}, {0, 1, 1}, {1, 0, 4}};
  s.pixel_segment = {{0, 0, 1, -1}, {2, 2, 2, 2}};
  // Object 0 (6 pixels): candidate k's roughness byte is base[k] + a per-pixel offset shared by
  // all candidates, so the means differ by the bases: spread (90 - 50) / 255. Metallic is the same
  // for every candidate: spread 0. Object 1 (1 pixel): roughness {200, 230, 210}, metallic {0, 10, 5}.
  const int base[3] = {50, 90, 70};
  const int r1[3] = {200, 230, 210}, m1[3] = {0, 10, 5};
  for (int k = 0; k < 3; ++k)
    for (size_t v = 0; v < 2; ++v)
      for (int y = 0; y < 2; ++y)
        for (int x = 0; x < 2; ++x) {
          uint8_t* px = const_cast<uint8_t*>(c.pixel(v, k, x, y));
          const int seg = s.pixel_segment[v][size_t(y * 2 + x)];
          if (seg < 0) {
            px[3] = 255, px[4] = 255;  // background: must not count
          } else if (s.segments[size_t(seg)].object == 0) {
            px[3] = uint8_t(base[k] + 3 * x + 5 * y + 7 * int(v));
            px[4] = uint8_t(40 + x + y);
          } else {
            px[3] = uint8_t(r1[k]), px[4] = uint8_t(m1[k]);
          }
        }
  CandidateSpread sp = candidate_spread(c, s, 3);
  EXPECT_NEAR(sp.roughness[0], 40.0f / 255, 1e-6);
  EXPECT_NEAR(sp.metallic[0], 0.0f, 1e-6);
  EXPECT_NEAR(sp.roughness[1], 30.0f / 255, 1e-6);
  EXPECT_NEAR(sp.metallic[1], 10.0f / 255, 1e-6);
  EXPECT_EQ(sp.known, (std::vector<uint8_t>{1, 1, 0}));
  s.pixel_segment.pop_back();
  EXPECT_THROW(candidate_spread(c, s, 3), std::invalid_argument);
}
