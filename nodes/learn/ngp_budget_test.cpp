// The budget rule against the two configurations it must reproduce: the published one at the
// published scene size, and a sound schedule at the demo's size.
#include "learn/ngp_budget.h"

#include <gtest/gtest.h>

namespace iif {
namespace {

TEST(NgpBudget, ReproducesThePublishedScheduleAtThePublishedSize) {
  // ~200 views of 320x640 (docs/method.md §5.5): 41.4 M rays per epoch, 10 epochs.
  NgpBudget b = ngp_budget(41'400'000, 10);
  EXPECT_EQ(b.batch, 65536);
  EXPECT_EQ(b.steps, 6320);
  EXPECT_EQ(b.tau_interval, 100);
}

TEST(NgpBudget, SmallScenesGetStepsAndDecayingTemperatures) {
  // The demo: 32 views of 160x120 = 614 400 rays per epoch.
  NgpBudget demo = ngp_budget(614'400, 10);
  EXPECT_EQ(demo.batch, 4096);
  EXPECT_EQ(demo.steps, 1500);
  EXPECT_EQ(demo.tau_interval, 24);  // 62.5 decays over the run
  // The published batch on the demo would give 94 steps and no decay at interval 100.
  NgpBudget fixed = ngp_budget(614'400, 10, 65536, 100);
  EXPECT_EQ(fixed.steps, 100);
  EXPECT_EQ(fixed.steps / fixed.tau_interval, 1);
  // A tiny scene: the batch bottoms out, every step still counts.
  NgpBudget tiny = ngp_budget(20'000, 2);
  EXPECT_EQ(tiny.batch, 1024);
  EXPECT_EQ(tiny.steps, 2 * 20);
  EXPECT_EQ(tiny.tau_interval, 1);
}

TEST(NgpBudget, ExplicitValuesAreKept) {
  NgpBudget b = ngp_budget(614'400, 6, 4096, 20);
  EXPECT_EQ(b.batch, 4096);
  EXPECT_EQ(b.tau_interval, 20);
  EXPECT_EQ(b.steps, 900);
  EXPECT_EQ(ngp_budget(614'400, 6, 4096, kNeverDecay).tau_interval, 0);
  // Batch derived, interval given; and the other way round.
  EXPECT_EQ(ngp_budget(41'400'000, 10, kAutoBudget, 7).batch, 65536);
  EXPECT_EQ(ngp_budget(41'400'000, 10, 8192, kAutoBudget).tau_interval, (10 * 5054 + 31) / 63);
}

TEST(NgpBudget, DegenerateInputsStayValid) {
  NgpBudget empty = ngp_budget(0, 10);
  EXPECT_EQ(empty.batch, 1024);
  EXPECT_GE(empty.tau_interval, 1);
  EXPECT_EQ(ngp_budget(1000, 0).steps, 0);
}

}  // namespace
}  // namespace iif
