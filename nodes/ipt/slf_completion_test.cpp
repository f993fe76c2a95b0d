#include "ipt/slf_completion.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>

#include "ipt/slf_completion_testing.h"

using namespace iif;
using namespace iif::ipt;

using namespace iif::ipt::test_support;

TEST(SlfCompletion, UnseenFloorGetsItsDiffuseReflectionOfTheKnownEmission) {
  for (bool down : {false, true}) {
    SCOPED_TRACE(down ? "floor wound facing down" : "floor wound facing up");
    Plates p(down);
    SlfCompletionOptions o;
    o.samples = 64;
    SlfCompletion c = complete_slf(p.mesh, *p.slf, p.emitters, p.field, o);
    EXPECT_GT(c.voxels, 100u);
    EXPECT_EQ(c.outside_points, 0u);
    EXPECT_EQ(c.slf->completed_voxels(), c.voxels);
    // The observed voxel keeps its value bit for bit.
    EXPECT_EQ(c.slf->lookup(Vec3f(-1.9f, 0.01f, -1.9f)), p.slf->lookup(Vec3f(-1.9f, 0.01f, -1.9f)));
    // Radiance out of a Lambertian floor under a uniform panel: kd x Le x view factor. Averaged
    // over a patch of voxels near the centre (each voxel is a 64-sample estimate).
    const Vec3f kd(0.6f, 0.4f, 0.2f);
    Vec3f got(0), want(0);
    for (int i = -3; i <= 3; ++i)
      for (int j = -3; j <= 3; ++j) {
        const float x = 0.19f * float(i), z = 0.19f * float(j);
        got += c.slf->lookup(Vec3f(x, 0.001f, z));
        want += kd * p.le * float(panel_factor(x, z));
      }
    for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(got[ch] / want[ch], 1.0, 0.04) << "channel " << ch;
    // Near the floor's edge the panel subtends less: the completion follows the view factor.
    const Vec3f edge = c.slf->lookup(Vec3f(1.9f, 0.001f, 0.0f));
    EXPECT_NEAR(edge.y / (kd.y * p.le.y * float(panel_factor(1.9, 0.0))), 1.0, 0.25);
    EXPECT_LT(edge.y, got.y / 49 * 0.8f);
    // Emitter triangles are not completed (the cache reads their Le, never the SLF).
    EXPECT_EQ(c.slf->lookup(Vec3f(0, 0.999f, 0)), Vec3f(0));
  }
}

TEST(SlfCompletion, DeterministicAndIndependentOfTheThreadCount) {
  Plates p;
  SlfCompletionOptions o;
  o.samples = 8;
  o.seed = 7;
  SlfCompletion a = complete_slf(p.mesh, *p.slf, p.emitters, p.field, o);
  SlfCompletion b;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    b = complete_slf(p.mesh, *p.slf, p.emitters, p.field, o);
  }
  EXPECT_EQ(a.slf->content_hash(), b.slf->content_hash());
  o.seed = 8;
  SlfCompletion d = complete_slf(p.mesh, *p.slf, p.emitters, p.field, o);
  EXPECT_NE(a.slf->content_hash(), d.slf->content_hash());
}

TEST(SlfCompletion, NoEmissionLeavesOnlyTheObservedLight) {
  // Without emitters the unseen floor reflects only what its cosine rays find in the SLF: the
  // panel, no emitter now, has no reading, so the floor's completed voxels are dark.
  Plates p;
  p.emitters.emitters = Emitters{};
  SlfCompletion c = complete_slf(p.mesh, *p.slf, p.emitters, p.field, SlfCompletionOptions{});
  EXPECT_GT(c.voxels, 100u);
  EXPECT_EQ(c.slf->lookup(Vec3f(0, 0.001f, 0)), Vec3f(0));
}

TEST(SurfaceLightField, CompletedVoxelsSerialiseAndNeverOverrideReadings) {
  Plates p;
  SlfCompletion c = complete_slf(p.mesh, *p.slf, p.emitters, p.field, SlfCompletionOptions{});
  Writer w;
  c.slf->serialize(w);
  Reader r(w.buffer());
  auto g = SurfaceLightField::deserialize(r);
  EXPECT_EQ(g->completed_voxels(), c.slf->completed_voxels());
  EXPECT_EQ(g->content_hash(), c.slf->content_hash());
  for (float x = -1.9f; x < 2; x += 0.3f) EXPECT_EQ(g->lookup(Vec3f(x, 0.001f, 0.3f)), c.slf->lookup(Vec3f(x, 0.001f, 0.3f)));
  // A key that lookup() already answers (the reading's voxel) cannot be completed.
  const uint32_t seen = uint32_t(p.slf->voxel_key(Vec3f(-1.9f, 0.01f, -1.9f)));
  EXPECT_THROW(p.slf->completed({seen}, {Vec3f(1)}), std::invalid_argument);
  EXPECT_THROW(p.slf->completed({5, 3}, {Vec3f(1), Vec3f(1)}), std::invalid_argument);  // unsorted
}
