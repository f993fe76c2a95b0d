// fit_with_cache (ipt/parameter_fit_pipeline.h) without a graph: the lit room of
// ipt/lit_room_testing.h, its transport cache, and a base field whose albedo is half the truth:
// the per-object fit brings the albedo back, the guard keeps it, and the report and metrics say so.
#include "ipt/parameter_fit_pipeline.h"

#include <gtest/gtest.h>

#include "ipt/lit_room_testing.h"
#include "ipt/transport_cache_build.h"

using namespace iif;
using namespace iif::ipt;

TEST(ParameterFitPipeline, RecoversTheAlbedoOfTheRoom) {
  const test_support::LitRoom room;
  TransportCacheBuildOptions co;
  co.sampling.diffuse_spp = 64;
  co.sampling.level_spp = {16, 16, 16, 32, 32, 16};
  co.reflection_samples = 16;
  auto cache = build_transport_cache(room.scene, room.gbuffers, *room.slf, room.truth, room.materials.get(), nullptr, co);
  const MaterialSample truth = test_support::kRoomMaterial;
  const Vec3f base_albedo = truth.albedo * 0.5f;
  const test_support::ConstantField base(test_support::constant_sample(base_albedo, truth.roughness, truth.metallic));
  ParameterFitOptions o;
  o.fit.optimizer = "adam";
  o.fit.learning_rate = 0.01;
  o.fit.batch = 2048;
  o.fit.steps_per_epoch = 150;
  o.fit.w_metallic = 0;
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
