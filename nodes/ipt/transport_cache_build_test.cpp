// build_transport_cache (ipt/transport_cache_build.h) without a graph, on the lit room of
// ipt/lit_room_testing.h with its true emitters: the cache rendered with the true material gives
// the views' pixels back; the diffuse skip and the training-pixel grid say what they did.
#include "ipt/transport_cache_build.h"

#include <gtest/gtest.h>

#include <cmath>

#include "ipt/lit_room_testing.h"

using namespace iif;
using namespace iif::ipt;

namespace {

using test_support::LitRoom;

TransportCacheBuildOptions small_options() {
  TransportCacheBuildOptions o;
  o.sampling.diffuse_spp = 64;
  o.sampling.level_spp = {16, 16, 16, 32, 32, 16};
  o.sampling.seed = 3;
  o.reflection_samples = 16;
  return o;
}

// L = kd D + ks S0(r) + S1(r) + Le, S0 / S1 linear in roughness between the levels (the fit's
// model, ipt/parameter_fit.h).
Vec3f render(const TransportCache& c, size_t i, const MaterialSample& m) {
  const auto& lv = c.levels;
  size_t l = 0;
  while (l + 2 < lv.size() && m.roughness > lv[l + 1]) ++l;
  const float u = (m.roughness - lv[l]) / (lv[l + 1] - lv[l]);
  const Vec3f s0 = c.S0(i, int(l)) * (1 - u) + c.S0(i, int(l + 1)) * u;
  const Vec3f s1 = c.S1(i, int(l)) * (1 - u) + c.S1(i, int(l + 1)) * u;
  Vec3f L;
  for (int ch = 0; ch < 3; ++ch) {
    const float kd = m.albedo[ch] * (1 - m.metallic), ks = 0.04f * (1 - m.metallic) + m.albedo[ch] * m.metallic;
    L[ch] = kd * c.D(i)[ch] + ks * s0[ch] + s1[ch] + c.Le(i)[ch];
  }
  return L;
}

}  // namespace

TEST(TransportCacheBuild, RendersTheViewsBack) {
  const LitRoom room;
  auto b = build_transport_cache(room.scene, room.gbuffers, *room.slf, room.truth, room.materials.get(), nullptr,
                                 small_options());
  const TransportCache& c = *b.cache;
  ASSERT_GT(c.size(), 1000u);
  EXPECT_EQ(b.metrics.at("pixels"), double(c.size()));
  EXPECT_EQ(b.metrics.at("rays"), double(c.rays));
  EXPECT_EQ(b.metrics.at("diffuse_objects"), 0.0);  // roughness 0.7: every object keeps its levels
  EXPECT_EQ(b.metrics.at("rays_saved_diffuse_skip"), 0.0);
  EXPECT_FALSE(b.metrics.count("path_rays"));
  EXPECT_TRUE(b.log.empty());
  double err = 0, norm = 0;
  size_t on_panel = 0;
  for (size_t i = 0; i < c.size(); ++i) {
    const TrainingPixel& tp = c.pixels[i];
    const Vec3f observed = rgb_at(room.scene.views[tp.view].image, tp.x, tp.y);
    const Vec3f L = render(c, i, test_support::kRoomMaterial);
    on_panel += c.sees_emitter[i];
    for (int ch = 0; ch < 3; ++ch) {
      err += double(L[ch] - observed[ch]) * double(L[ch] - observed[ch]);
      norm += double(observed[ch]) * double(observed[ch]);
    }
  }
  EXPECT_GT(on_panel, 50u);
  EXPECT_LT(std::sqrt(err / norm), 0.05);  // relative RMS over every pixel and channel
}

// Objects diffuse in the base field get the roughness-1 level only: reported in the log and the
// metrics, and fewer rays traced.
TEST(TransportCacheBuild, DiffuseObjectsSkipTheirSpecularLevels) {
  const LitRoom room;
  const test_support::ConstantField rough(test_support::constant_sample(Vec3f(0.5f), 0.95f, 0.0f));
  auto o = small_options();
  auto full = build_transport_cache(room.scene, room.gbuffers, *room.slf, room.truth, room.materials.get(), nullptr, o);
  auto skip = build_transport_cache(room.scene, room.gbuffers, *room.slf, room.truth, &rough, nullptr, o);
  const size_t objects = room.scene.mesh.num_objects();
  EXPECT_EQ(skip.metrics.at("diffuse_objects") + skip.metrics.at("specular_objects"), double(objects));
  EXPECT_GT(skip.metrics.at("diffuse_objects"), 2.0);  // the shell, the panel and the boxes in view
  EXPECT_GT(skip.metrics.at("rays_saved_diffuse_skip"), 0.0);
  EXPECT_LT(skip.metrics.at("rays"), full.metrics.at("rays"));
  ASSERT_EQ(skip.log.size(), 1u);
  EXPECT_EQ(skip.log[0].rfind("skip: ", 0), 0u) << skip.log[0];
  EXPECT_EQ(skip.cache->object_specular[0], 0);
  // Subsampled: a coarser grid, said so.
  o.max_pixels = 500;
  auto coarse = build_transport_cache(room.scene, room.gbuffers, *room.slf, room.truth, nullptr, nullptr, o);
  EXPECT_GT(coarse.cache->stride, 1);
  EXPECT_LE(coarse.cache->size(), 500u);
  ASSERT_EQ(coarse.log.size(), 1u);
  EXPECT_EQ(coarse.log[0].rfind("training pixels: ", 0), 0u) << coarse.log[0];
}

// The parameter fit reads surfaces: the cache's training pixels leave the brackets out
// (ipt/brackets.h), and are the normal views' pixels, the same as without the bracket.
TEST(TransportCacheBuild, LeavesTheBracketsOut) {
  const LitRoom room;
  const test_support::BracketedRoom bracketed(room);
  auto o = small_options();
  o.sampling.diffuse_spp = 4;
  o.sampling.level_spp = {2, 2, 2, 2, 2, 2};
  const auto b = build_transport_cache(*bracketed.scene, bracketed.gbuffers, *room.slf, room.truth, nullptr, nullptr, o);
  const auto n = build_transport_cache(*test_support::ldr_copy(room), room.gbuffers, *room.slf, room.truth, nullptr, nullptr, o);
  ASSERT_EQ(b.cache->size(), n.cache->size());
  for (const TrainingPixel& p : b.cache->pixels) EXPECT_LT(p.view, 3u) << "a bracket pixel in the cache";
}
