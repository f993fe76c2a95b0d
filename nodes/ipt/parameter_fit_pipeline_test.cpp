// fit_with_cache (ipt/parameter_fit_pipeline.h) without a graph: the lit room of
// ipt/lit_room_testing.h, its transport cache, and a base field whose albedo is half the truth:
// the per-object fit brings the albedo back, the guard keeps it, and the report and metrics say so.
#include "ipt/parameter_fit_pipeline.h"

#include <gtest/gtest.h>

#include "ipt/lit_room_testing.h"
#include "ipt/transport_cache_build.h"

using namespace iif;
using namespace iif::ipt;

namespace {

// A cache of the room lit by `emitters` at a few samples per pixel (with the emitters' part).
TransportCacheBuild room_cache(const test_support::LitRoom& room, const EmitterSet& emitters, bool emitter_part = true) {
  TransportCacheBuildOptions co;
  co.sampling.diffuse_spp = 64;
  co.sampling.level_spp = {16, 16, 16, 32, 32, 16};
  co.reflection_samples = 16;
  co.emitter_part = emitter_part;
  return build_transport_cache(room.scene, room.gbuffers, *room.slf, emitters, room.materials.get(), nullptr, co);
}

ParameterFitOptions adam_fit(int steps_per_epoch) {
  ParameterFitOptions o;
  o.fit.optimizer = "adam";
  o.fit.learning_rate = 0.01;
  o.fit.batch = 2048;
  o.fit.steps_per_epoch = steps_per_epoch;
  o.fit.w_metallic = 0;
  return o;
}

}  // namespace

TEST(ParameterFitPipeline, RecoversTheAlbedoOfTheRoom) {
  const test_support::LitRoom room;
  auto cache = room_cache(room, room.truth);
  const MaterialSample truth = test_support::kRoomMaterial;
  const Vec3f base_albedo = truth.albedo * 0.5f;
  const test_support::ConstantField base(test_support::constant_sample(base_albedo, truth.roughness, truth.metallic));
  const ParameterFitOptions o = adam_fit(150);
  const size_t objects = room.scene.mesh.num_objects();
  auto r = fit_with_cache(room.scene, *cache.cache, base, MonotoneCrf(32), nullptr, o);

  EXPECT_FALSE(r.crf_fitted);  // HDR input
  ASSERT_EQ(r.infos.size(), 3u) << r.infos.back();
  EXPECT_EQ(r.infos[0].rfind("skip: HDR input", 0), 0u);
  // The base field's roughness is the truth, so what the fit does to it is noise, which the
  // held-out views do not confirm: the roughness guard sets it back and says so.
  EXPECT_EQ(r.infos[1].rfind("guard: the fitted roughness of", 0), 0u) << r.infos[1];
  EXPECT_EQ(r.infos[2].rfind("no candidates/segments connected", 0), 0u);
  size_t emitter_pixels = 0;
  for (uint8_t e : cache.cache->sees_emitter) emitter_pixels += e;
  EXPECT_EQ(r.metrics.at("dropped_emitter_pixels"), double(emitter_pixels));
  EXPECT_EQ(r.metrics.at("pixels"), double(cache.cache->size() - emitter_pixels));
  EXPECT_LT(r.metrics.at("loss_final"), 0.5 * r.metrics.at("loss_initial"));  // 0.36: the rest is the noise of images and cache
  EXPECT_EQ(r.metrics.at("warnings"), double(r.warnings.size()));
  EXPECT_TRUE(r.metrics.count("holdout_loss_final"));
  ASSERT_EQ(r.params.object.size(), objects * kObjectParams);
  // The shell (object 0: floor, walls, ceiling; most of the pixels) gets its albedo back.
  Vec3f a;
  float rough, metal;
  apply_object_transform(&r.params.object[0], base_albedo, truth.roughness, truth.metallic, a, rough, metal);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(a[c] / truth.albedo[c], 1.0, 0.03) << "channel " << c;  // 1.2 % when written
  // The panel's pixels all see an emitter: dropped, so it has no pixels and keeps identity.
  EXPECT_EQ(r.report["objects"][test_support::kPanel]["pixels"], 0);
  ASSERT_EQ(r.report["objects"].size(), objects);
  EXPECT_EQ(r.report["objects"][0]["guard"], "fitted");
  EXPECT_EQ(r.report["objects"][0]["roughness_guard"], "reverted");
  EXPECT_EQ(rough, truth.roughness);
  EXPECT_GE(r.metrics.at("reverted_roughness"), 1.0);
  EXPECT_EQ(r.report["crf_fitted"], false);
  EXPECT_EQ(r.report["warnings"].size(), r.warnings.size());
}

// With emitter_tint on, emitters solved too blue and not red enough (the cache built with the
// panel's radiance times a colour gain) and the true albedo as the base field: in this room nearly
// all the light on every object is the panel's, so the share of emitter light hardly varies within
// an object and the per-object transforms absorb the colour; the held-out loss moves by 0.4 % over
// the whole search (its minimum is not the true colour), under the 2 % margin, so the search keeps
// the solved colour and says so instead of applying a gain the data do not determine.
TEST(ParameterFitPipeline, TheEmitterColourSearchKeepsAColourTheDataDoNotDetermine) {
  const test_support::LitRoom room;
  const MaterialSample truth = test_support::kRoomMaterial;
  const test_support::ConstantField base(test_support::constant_sample(truth.albedo, truth.roughness, truth.metallic));
  ParameterFitOptions o = adam_fit(100);
  o.emitter_tint = true;
  EmitterSet tinted;
  tinted.emitters = room.truth.emitters;
  for (Vec3f& le : tinted.emitters.radiance) le = le * emitter_gain(-0.3, 0.3);
  auto cache = room_cache(room, tinted);
  ASSERT_TRUE(cache.cache->has_emitter_part());
  auto r = fit_with_cache(room.scene, *cache.cache, base, MonotoneCrf(32), nullptr, o);
  const auto& t = r.report["emitter_tint"];
  EXPECT_EQ(r.metrics.at("emitter_tint_applied"), 0.0) << t.dump();
  EXPECT_EQ(t["applied"], false);
  EXPECT_EQ(t["gain"][0], 1.0);
  EXPECT_GE(t["trials_log_r_log_b_bake_loss"].size(), 5u);  // it searched
  const double without = t["held_out_loss_without"];
  for (const auto& trial : t["trials_log_r_log_b_bake_loss"]) EXPECT_GT(trial[3].get<double>(), 0.98 * without);
  bool said = false;
  for (const auto& m : r.infos) said |= m.rfind("emitters' colour kept as solved: no emitter colour lowers", 0) == 0;
  EXPECT_TRUE(said);

  // A cache built without the emitters' part (the cache's default): nothing to search, and it says so.
  auto bare = room_cache(room, tinted, /*emitter_part=*/false);
  EXPECT_FALSE(bare.cache->has_emitter_part());
  auto no_part = fit_with_cache(room.scene, *bare.cache, base, MonotoneCrf(32), nullptr, o);
  EXPECT_EQ(no_part.metrics.at("emitter_tint_applied"), 0.0);
  EXPECT_NE(no_part.report["emitter_tint"]["why"].get<std::string>().find("emitter_part = true"), std::string::npos);
  EXPECT_EQ(bare.cache->data, cache.cache->data);  // the same D, S0, S1, Le either way

  o.emitter_tint = false;  // the default: no search, no trials
  auto off = fit_with_cache(room.scene, *cache.cache, base, MonotoneCrf(32), nullptr, o);
  EXPECT_EQ(off.report["emitter_tint"]["why"], "off (emitter_tint = false)");
  EXPECT_TRUE(off.report["emitter_tint"]["trials_log_r_log_b_bake_loss"].empty());

  // With the baked colour searched too: one light, one colour everywhere, so no exponent helps
  // either; nothing is applied and the output is the plain fit's, bit for bit.
  o.emitter_tint = true;
  o.tint.max_bake = 1.5;
  auto baked = fit_with_cache(room.scene, *cache.cache, base, MonotoneCrf(32), nullptr, o);
  const auto& tb = baked.report["emitter_tint"];
  EXPECT_EQ(tb["applied"], false) << tb.dump();
  EXPECT_EQ(baked.metrics.at("shading_bake"), 0.0);
  bool baked_tried = false;
  for (const auto& trial : tb["trials_log_r_log_b_bake_loss"]) baked_tried |= trial[2].get<double>() > 0;
  EXPECT_TRUE(baked_tried);
  EXPECT_EQ(baked.params.object, r.params.object);
}

// The debake's regression in the pipeline: a constant base albedo does not follow the light, so
// the slope is exactly 0, nothing is taken out, and the output is the plain fit's bit for bit;
// the report and an info line say what the regression saw.
TEST(ParameterFitPipeline, TheDebakeTakesNothingOutOfAnAlbedoThatDoesNotFollowTheLight) {
  const test_support::LitRoom room;
  const MaterialSample truth = test_support::kRoomMaterial;
  const test_support::ConstantField base(test_support::constant_sample(truth.albedo, truth.roughness, truth.metallic));
  auto cache = room_cache(room, room.truth);
  ParameterFitOptions o = adam_fit(60);
  auto plain = fit_with_cache(room.scene, *cache.cache, base, MonotoneCrf(32), nullptr, o);
  EXPECT_FALSE(plain.report.contains("baked_shading"));
  o.debake = true;
  auto r = fit_with_cache(room.scene, *cache.cache, base, MonotoneCrf(32), nullptr, o);
  const auto& b = r.report["baked_shading"];
  EXPECT_EQ(b["bake"], 0.0) << b.dump();
  EXPECT_NEAR(b["slope"].get<double>(), 0.0, 1e-9);
  EXPECT_GT(b["pixels"].get<size_t>(), 0u);
  EXPECT_EQ(r.metrics.at("shading_bake"), 0.0);
  EXPECT_TRUE(r.metrics.count("shading_bake_spread"));
  bool said = false;
  for (const auto& m : r.infos) said |= m.rfind("baked shading colour", 0) == 0;
  EXPECT_TRUE(said);
  EXPECT_EQ(r.params.object, plain.params.object);
}
