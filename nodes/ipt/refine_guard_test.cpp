#include "ipt/refine_guard.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "core/rng.h"
#include "ipt/refined_albedo_field.h"

using namespace iif;
using namespace iif::ipt;

namespace {

uint64_t cell_of(int32_t object, uint64_t k) { return (uint64_t(object) << (3 * CellGrid::kAxisBits)) | k; }

// `per_view` observations of one cell in each of `views` views, rendered as HDR radiance from
// the true albedo `truth` (times `light_gain` in the views gain_view says), input albedo `input`.
void add_cell(std::vector<RefineObservation>& out, uint64_t cell, int views, int per_view, Vec3f truth, Vec3f input,
              Pcg32& rng, float light_gain = 1, bool (*gain_view)(int) = nullptr) {
  for (int v = 0; v < views; ++v)
    for (int i = 0; i < per_view; ++i) {
      RefineObservation ob;
      ob.cell = cell;
      ob.view = uint32_t(v);
      ob.albedo = input;
      const float k = 0.4f + 0.5f * rng.uniform();
      ob.coef = Vec3f(k);
      ob.rest = Vec3f(0.02f);
      const float g = gain_view && gain_view(v) ? light_gain : 1.0f;
      for (int c = 0; c < 3; ++c) ob.observed[c] = g * truth[c] * k + ob.rest[c];
      out.push_back(ob);
    }
}

void sort_by_cell(std::vector<RefineObservation>& obs) {
  std::stable_sort(obs.begin(), obs.end(), [](const auto& a, const auto& b) { return a.cell < b.cell; });
}

RefineOptions hdr() {
  RefineOptions o;
  o.ldr = false;
  return o;
}

bool training_view(int v) { return v % 8 != 4; }  // the views the guard does not hold out (stride 8)

}  // namespace

// Object 0 carries a texture the input lacks (the same in every view): its corrections lower the
// held-out loss and are kept. Object 1's training views see light the cache lacks (1.5x), its
// held-out views do not: the refinement raises its albedo, the held-out views disagree, and the
// guard puts both its cells back to the input value.
TEST(RefineGuard, KeepsATextureAndRevertsLightThatOnlyTheTrainingViewsSee) {
  Pcg32 rng(3);
  std::vector<RefineObservation> obs;
  add_cell(obs, cell_of(0, 1), 16, 20, Vec3f(0.7f, 0.5f, 0.3f), Vec3f(0.5f), rng);
  add_cell(obs, cell_of(0, 2), 16, 20, Vec3f(0.3f, 0.5f, 0.7f), Vec3f(0.5f), rng);
  add_cell(obs, cell_of(1, 1), 16, 20, Vec3f(0.4f), Vec3f(0.4f), rng, 1.5f, training_view);
  add_cell(obs, cell_of(1, 2), 16, 20, Vec3f(0.6f), Vec3f(0.6f), rng, 1.5f, training_view);
  sort_by_cell(obs);
  HoldoutOptions h;  // stride 8: views 4 and 12 held out
  GuardedRefinement g = refine_cells_guarded(obs, 2, MonotoneCrf::gamma(2.2f), hdr(), h);

  EXPECT_EQ(g.split.held_out.size(), 4u * 2 * 20);  // 4 cells x 2 views x 20 observations (>= min_pixels per object)
  EXPECT_EQ(g.split.object_mode[0], HoldoutMode::views);
  for (uint32_t i : g.split.held_out) EXPECT_EQ(obs[i].view % 8, 4u);
  ASSERT_EQ(g.objects.size(), 2u);
  EXPECT_TRUE(g.objects[0].kept);
  EXPECT_LT(g.objects[0].loss_refined, 0.1 * g.objects[0].loss_input);
  EXPECT_FALSE(g.objects[1].kept);
  EXPECT_EQ(g.objects[1].cells, 2u);
  EXPECT_GT(g.objects[1].loss_refined, g.objects[1].loss_input);  // the input's albedo was right
  EXPECT_EQ(g.reverted_objects, 1u);
  ASSERT_EQ(g.result.cells.size(), 2u);  // only object 0's cells remain
  for (uint64_t c : g.result.cells) EXPECT_EQ(CellGrid::object_of(c), 0);
  EXPECT_NEAR(g.result.delta[0].x, 0.2f, 0.02f);  // cell (0, 1): 0.5 -> ~0.7 (shrunk by n / (n + lambda))
  EXPECT_LT(g.holdout_loss_final, g.holdout_loss_input);

  // Without the guard's verdict the same training data would have kept object 1's corrections.
  std::vector<RefineObservation> train;
  for (uint32_t i : g.split.train) train.push_back(obs[i]);
  RefineResult plain = refine_cells(train, MonotoneCrf::gamma(2.2f), hdr());
  EXPECT_EQ(plain.cells.size(), 4u);
}

// Fewer than 2 x stride views: every object holds out a seeded pixel subset; a clean texture
// is kept, and the split does not depend on anything but the seed.
TEST(RefineGuard, PixelSubsetWithFewViews) {
  Pcg32 rng(5);
  std::vector<RefineObservation> obs;
  add_cell(obs, cell_of(0, 7), 4, 40, Vec3f(0.8f, 0.6f, 0.2f), Vec3f(0.5f), rng);
  HoldoutOptions h;
  h.seed = 11;
  GuardedRefinement a = refine_cells_guarded(obs, 1, MonotoneCrf::gamma(2.2f), hdr(), h);
  GuardedRefinement b = refine_cells_guarded(obs, 1, MonotoneCrf::gamma(2.2f), hdr(), h);
  EXPECT_EQ(a.split.object_mode[0], HoldoutMode::pixels);
  EXPECT_GT(a.split.held_out.size(), 5u);
  EXPECT_LT(a.split.held_out.size(), 40u);
  EXPECT_EQ(a.split.held_out, b.split.held_out);
  EXPECT_TRUE(a.objects[0].kept);
  EXPECT_EQ(a.result.cells.size(), 1u);
}

// An object with corrections but no held-out observation (a pixel subset of 1 in 1000 that, for
// this seed, draws none of its 32) has nothing that shows its corrections help: reverted.
TEST(RefineGuard, NoHeldOutObservationsReverts) {
  Pcg32 rng(7);
  std::vector<RefineObservation> obs;
  add_cell(obs, cell_of(0, 1), 4, 8, Vec3f(0.7f), Vec3f(0.5f), rng);
  HoldoutOptions h;
  h.stride = 1000;
  h.seed = 1;
  GuardedRefinement g = refine_cells_guarded(obs, 1, MonotoneCrf::gamma(2.2f), hdr(), h);
  ASSERT_TRUE(g.split.held_out.empty()) << "the seeded subset drew an observation: choose another seed";
  EXPECT_EQ(g.objects[0].cells, 1u);
  EXPECT_FALSE(g.objects[0].kept);
  EXPECT_EQ(g.reverted_objects, 1u);
  EXPECT_TRUE(g.result.cells.empty());
}

TEST(RefineGuard, ObjectOutsideTheSceneIsAnError) {
  Pcg32 rng(9);
  std::vector<RefineObservation> obs;
  add_cell(obs, cell_of(3, 1), 2, 4, Vec3f(0.5f), Vec3f(0.5f), rng);
  EXPECT_THROW(refine_cells_guarded(obs, 2, MonotoneCrf::gamma(2.2f), hdr(), HoldoutOptions{}), std::invalid_argument);
}
