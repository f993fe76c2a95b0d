// solve_lighting (ipt/lighting_pipeline.h) without a graph: a closed room lit by one ceiling panel
// (ipt/lit_room_testing.h) must come out with the panel as its emitter and the panel's radiance.
#include "ipt/lighting_pipeline.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "ipt/lit_room_testing.h"

using namespace iif;
using namespace iif::ipt;

namespace {

using test_support::kPanel;
using Room = test_support::LitRoom;
const Vec3f kTruth = test_support::kPanelRadiance;

// The room's images hold direct light only (its default depth), so nothing lights the surfaces no
// view saw: model_unseen off, as that world has it.
LightingPipelineOptions small_options() {
  LightingPipelineOptions o;
  o.model_unseen = false;
  o.spp = 32;
  o.reflection_samples = 16;
  o.seed = 7;
  return o;
}

}  // namespace

TEST(LightingPipeline, FindsThePanelOfAClosedRoom) {
  const Room room;
  LightingResult r = solve_lighting(room.scene, room.gbuffers, *room.slf, *room.materials, MonotoneCrf(), small_options());
  ASSERT_TRUE(r.skipped.empty()) << r.skipped;
  const EmitterSet& es = *r.emitters;
  ASSERT_EQ(es.emitters.triangles.size(), es.emitters.radiance.size());
  // Both panel triangles are seen, detected and kept, with the panel's radiance (up to the
  // transport's and the images' Monte-Carlo noise: 0.3 % when written).
  for (uint32_t t : room.panel) {
    auto it = std::find(es.emitters.triangles.begin(), es.emitters.triangles.end(), t);
    ASSERT_NE(it, es.emitters.triangles.end()) << "panel triangle " << t << " is not an emitter";
    const Vec3f le = es.emitters.radiance[size_t(it - es.emitters.triangles.begin())];
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(le[c] / kTruth[c], 1.0, 0.03) << "triangle " << t << " channel " << c;
  }
  // Whatever else the never-observed candidates kept carries next to none of the panel's power.
  double panel_power = 0, other_power = 0;
  for (size_t i = 0; i < es.emitters.triangles.size(); ++i) {
    const uint32_t t = es.emitters.triangles[i];
    const Vec3f& le = es.emitters.radiance[i];
    const double p = (double(le.x) + le.y + le.z) / 3.0 * triangle_area(room.scene.mesh, t);
    (room.scene.mesh.object_id[t] == kPanel ? panel_power : other_power) += p;
  }
  EXPECT_LT(other_power, 0.05 * panel_power);
  // The metrics say the same, and the light explains the images.
  EXPECT_EQ(r.metrics.at("emitters_detected"), 2.0);
  EXPECT_EQ(r.metrics.at("emitters_kept"), double(es.emitters.triangles.size()));
  EXPECT_EQ(r.metrics.at("unobserved_kept"), double(es.unobserved.size()));
  EXPECT_EQ(r.metrics.at("emitters_grouped_by_object"), 0.0);
  EXPECT_EQ(r.metrics.at("solve_converged"), 1.0);
  EXPECT_EQ(r.metrics.at("saturated_fraction"), 0.0);  // HDR input
  EXPECT_GT(r.metrics.at("pixels"), 1000.0);
  EXPECT_LT(r.metrics.at("residual"), 0.05);  // 0.018 when written
  EXPECT_TRUE(r.metrics.count("residual.object1"));
  EXPECT_TRUE(r.warnings().empty()) << r.warnings().front();
}

// The same room with its first bounce in the images (depth 2) and no surface light field at all
// (no view's reading counts). The panel is pinned by its own HDR pixels either way; what the
// model of the unseen surfaces changes is how well the floor and walls are explained: their
// first bounce is in the transport now, so the loss halves (returning 0 for them leaves it all
// in the residual). A modelled bounce of the wrong size (a factor pi, a missing cosine) would
// raise the loss instead.
TEST(LightingPipeline, UnseenSurfacesReflectLightIntoTheTransport) {
  const Room room(test_support::kRoomMaterial, 64, 2);
  struct Run {
    double ratio, loss, residual;
  };
  auto run = [&](bool model_unseen) {
    auto o = small_options();
    o.model_unseen = model_unseen;
    LightingResult r = solve_lighting(room.scene, room.gbuffers, *room.slf, *room.materials, MonotoneCrf(), o);
    EXPECT_EQ(r.metrics.at("indirect_unseen_fraction"), 1.0);  // the SLF is empty
    const EmitterSet& es = *r.emitters;
    double sum = 0;
    int n = 0;
    for (uint32_t t : room.panel) {
      auto it = std::find(es.emitters.triangles.begin(), es.emitters.triangles.end(), t);
      if (it == es.emitters.triangles.end()) continue;
      const Vec3f le = es.emitters.radiance[size_t(it - es.emitters.triangles.begin())];
      for (int c = 0; c < 3; ++c) sum += le[c] / kTruth[c], ++n;
    }
    EXPECT_EQ(n, 3 * int(room.panel.size()));
    return Run{n ? sum / n : 0.0, r.metrics.at("loss"), r.metrics.at("residual")};
  };
  const Run modelled = run(true), zero = run(false);
  EXPECT_NEAR(modelled.ratio, 1.0, 0.03);
  EXPECT_NEAR(zero.ratio, 1.0, 0.03);
  EXPECT_LT(modelled.loss, 0.7 * zero.loss);  // 4.3e-5 against 8.8e-5 when written
  EXPECT_LT(modelled.residual, zero.residual);  // 0.023 against 0.033
}

// Same inputs and options, same result: the transport's samples come from the seed only.
TEST(LightingPipeline, IsAFunctionOfItsInputsAndSeed) {
  const Room room;
  auto o = small_options();
  o.unobserved_emitters = false;
  LightingResult a = solve_lighting(room.scene, room.gbuffers, *room.slf, *room.materials, MonotoneCrf(), o);
  LightingResult b = solve_lighting(room.scene, room.gbuffers, *room.slf, *room.materials, MonotoneCrf(), o);
  EXPECT_EQ(a.emitters->emitters.triangles, b.emitters->emitters.triangles);
  ASSERT_EQ(a.emitters->emitters.radiance.size(), b.emitters->emitters.radiance.size());
  for (size_t i = 0; i < a.emitters->emitters.radiance.size(); ++i)
    for (int c = 0; c < 3; ++c) EXPECT_EQ(a.emitters->emitters.radiance[i][c], b.emitters->emitters.radiance[i][c]);
  EXPECT_EQ(a.metrics.at("loss"), b.metrics.at("loss"));
  EXPECT_EQ(a.metrics.at("unobserved_candidates"), 0.0);
}

// Nothing bright enough and no never-observed candidate: a warning and a skip, no emitters.
TEST(LightingPipeline, NoEmitterIsASkipWithAWarning) {
  const Room room;
  auto o = small_options();
  o.unobserved_emitters = false;
  o.detection.hdr_threshold = 1e6f;
  LightingResult r = solve_lighting(room.scene, room.gbuffers, *room.slf, *room.materials, MonotoneCrf(), o);
  EXPECT_FALSE(r.skipped.empty());
  EXPECT_TRUE(r.emitters->emitters.empty());
  ASSERT_EQ(r.warnings().size(), 1u);
  EXPECT_NE(r.warnings()[0].find("no emitter detected"), std::string::npos);
  EXPECT_EQ(r.metrics.at("emitters_kept"), 0.0);
  EXPECT_FALSE(r.metrics.count("loss"));
}

// The iterative method cannot take the never-observed candidates (they need the linear solve's
// prior): a warning, and the detected panel alone.
TEST(LightingPipeline, IterativeMethodWarnsAboutUnobservedCandidates) {
  const Room room;
  auto o = small_options();
  o.method = LightingMethod::Iterative;
  o.iterations = 50;
  LightingResult r = solve_lighting(room.scene, room.gbuffers, *room.slf, *room.materials, MonotoneCrf(), o);
  ASSERT_FALSE(r.warnings().empty());
  EXPECT_NE(r.warnings()[0].find("unobserved_emitters needs method \"linear\""), std::string::npos);
  EXPECT_EQ(r.metrics.at("unobserved_candidates"), 0.0);
  EXPECT_TRUE(r.emitters->unobserved.empty());
}

namespace {

// The mean solved radiance of the room's panel triangles (0 where none was kept).
Vec3f panel_radiance(const Room& room, const EmitterSet& es) {
  Vec3f sum(0);
  int n = 0;
  for (size_t i = 0; i < es.emitters.triangles.size(); ++i)
    if (std::count(room.panel.begin(), room.panel.end(), es.emitters.triangles[i])) {
      sum += es.emitters.radiance[i];
      ++n;
    }
  return n ? sum / float(n) : Vec3f(0);
}

}  // namespace

// A prior whose albedo took 30 % of blue from the light (as the simulated and real priors do,
// docs/inverse-rendering.md "The emitters' colour"), and LDR views in which the panel clips: the
// panel is known only through the surfaces, and its blue comes out 1/1.3 of the truth. A bracket
// of one view reads the panel below the clip; its interior pixels are the panel's radiance,
// weighed as read at the median exposure, and the colour comes back. The bracket's other pixels
// are left out of the solve (the training pixels are the three normal views').
TEST(LightingPipeline, ABracketMeasuresALightTheOtherViewsClip) {
  const Room room;
  const test_support::ConstantField tinted(test_support::constant_sample(test_support::kRoomMaterial.albedo * Vec3f(1, 1, 1.3f), 0.7f, 0.0f));
  const auto clipped = test_support::ldr_copy(room, 1.0f);
  const LightingResult without = solve_lighting(*clipped, room.gbuffers, *room.slf, tinted, MonotoneCrf(), small_options());
  ASSERT_TRUE(without.skipped.empty()) << without.skipped;
  const Vec3f biased = panel_radiance(room, *without.emitters);
  EXPECT_LT(biased.z, 0.85f * kTruth.z) << "premise: the surfaces alone take the prior's tint out of the light";
  EXPECT_FALSE(without.metrics.count("bracket_readings"));

  const test_support::BracketedRoom bracketed(room);
  const LightingResult with = solve_lighting(*bracketed.scene, bracketed.gbuffers, *room.slf, tinted, MonotoneCrf(), small_options());
  ASSERT_TRUE(with.skipped.empty()) << with.skipped;
  EXPECT_EQ(with.metrics.at("bracket_views"), 1.0);
  EXPECT_GE(with.metrics.at("bracket_readings"), 5.0);
  EXPECT_EQ(with.metrics.at("pixels"), without.metrics.at("pixels") + with.metrics.at("bracket_readings"));
  const Vec3f le = panel_radiance(room, *with.emitters);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(le[c] / kTruth[c], 1.0, 0.05) << "channel " << c;
}
