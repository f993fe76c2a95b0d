// Adaptive sampling of the material maps (render_material_maps with probe_spp): pixels at an
// object boundary or a silhouette, or whose probes disagree, are the full render's bit for bit,
// every other pixel is the mean over its probes, bit for bit a render with probe_sampling();
// without probes nothing changes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include "core/rng.h"
#include "fusion/analytic_field_test_util.h"
#include "fusion/material_render.h"
#include "render/ray_scene.h"
#include "scene/scene.h"

namespace iif {
namespace {

using testing_util::plane_scene;
using testing_util::StripesField;

SubpixelSampling sixteen_samples() {
  SubpixelSampling s;
  s.spp = 16;
  s.seed = 7;
  return s;
}

// Every pixel of `adaptive` is, bit for bit, `full`'s where is_full(x, y) and `probes`' elsewhere.
void expect_pixels(const MaterialMaps& adaptive, const MaterialMaps& full, const MaterialMaps& probes,
                   const std::function<bool(int, int)>& is_full) {
  const ViewMaps &a = adaptive.views[0], &f = full.views[0], &p = probes.views[0];
  for (int y = 0; y < a.albedo.height; ++y)
    for (int x = 0; x < a.albedo.width; ++x) {
      const ViewMaps& want = is_full(x, y) ? f : p;
      for (int c = 0; c < 3; ++c) EXPECT_EQ(a.albedo.at(x, y, c), want.albedo.at(x, y, c)) << x << "," << y;
      EXPECT_EQ(a.roughness.at(x, y), want.roughness.at(x, y)) << x << "," << y;
      EXPECT_EQ(a.metallic.at(x, y), want.metallic.at(x, y)) << x << "," << y;
    }
}

void expect_columns(const MaterialMaps& adaptive, const MaterialMaps& full, const MaterialMaps& probes,
                    const std::vector<int>& full_columns) {
  expect_pixels(adaptive, full, probes, [&](int x, int) {
    return std::find(full_columns.begin(), full_columns.end(), x) != full_columns.end();
  });
}

// Probes whatever their spread unless a tolerance is given.
MaterialMaps render(const Scene& scene, const SubpixelSampling& sampling, int probe_spp, MapRenderCounts* counts = nullptr,
                    float tolerance = 1e30f) {
  const RayScene rays(scene.mesh);
  MapRenderOptions o;
  o.probe_spp = probe_spp;
  o.probe_tolerance = tolerance;
  return render_material_maps(StripesField(), scene, rays, sampling, nullptr, o, counts);
}

TEST(AdaptiveMaterialMaps, ABoundaryOnAPixelEdgeSendsBothNeighboursToTheFullSamples) {
  // The seam at u = 6: every probe of column 5 sees object 0 and of column 6 object 1, so only
  // the neighbour rule finds the boundary.
  const auto owned = plane_scene(0.0f, 4.0f);
  const Scene& scene = *owned;
  MapRenderCounts counts;
  const MaterialMaps adaptive = render(scene, sixteen_samples(), 4, &counts);
  EXPECT_EQ(counts.pixels, 96u);
  EXPECT_EQ(counts.full_pixels, 16u);
  expect_columns(adaptive, render(scene, sixteen_samples(), 0), render(scene, probe_sampling(sixteen_samples(), 4), 0),
                 {5, 6});
}

TEST(AdaptiveMaterialMaps, MixedProbesAndSilhouettesGetTheFullSamples) {
  // The seam at u = 6.5 (column 6's probes see both objects), the plane's edge at u = 11
  // (column 11's probes all miss).
  const auto owned = plane_scene(0.25f, 2.5f);
  const Scene& scene = *owned;
  MapRenderCounts counts;
  const MaterialMaps adaptive = render(scene, sixteen_samples(), 4, &counts);
  EXPECT_EQ(counts.full_pixels, 40u);
  const MaterialMaps full = render(scene, sixteen_samples(), 0);
  expect_columns(adaptive, full, render(scene, probe_sampling(sixteen_samples(), 4), 0), {5, 6, 7, 10, 11});
  EXPECT_EQ(full.views[0].albedo.at(11, 3, 0), 0.0f);  // the misses' background
  EXPECT_GT(full.views[0].albedo.at(10, 3, 0), 0.0f);
}

TEST(AdaptiveMaterialMaps, ProbesThatDisagreeSendThePixelToTheFullSamples) {
  // The rule computed independently: the probes traced as a G-buffer with the probes' sampling,
  // the field queried at them, a pixel's spread the largest range of a channel among its probes.
  const auto owned = plane_scene(0.0f, 4.0f);
  const Scene& scene = *owned;
  const SubpixelSampling probe = probe_sampling(sixteen_samples(), 4);
  const RayScene rays(scene.mesh);
  const GBuffer g = render_gbuffer(rays, scene.views[0].camera, 4, probe.pattern, mix_seed(probe.seed, 0));
  std::vector<float> spread(96);
  for (int p = 0; p < 96; ++p) {
    MaterialSample r[4];
    int32_t objects[4];
    Vec3f points[4];
    for (int s = 0; s < 4; ++s) points[s] = g.samples[size_t(p) * 4 + s].position, objects[s] = g.samples[size_t(p) * 4 + s].object;
    StripesField().query(0, points, objects, 4, r);
    for (int s = 0; s < 4; ++s)
      for (int t = 0; t < 4; ++t) {
        const float d[5] = {r[s].albedo[0] - r[t].albedo[0], r[s].albedo[1] - r[t].albedo[1],
                            r[s].albedo[2] - r[t].albedo[2], r[s].roughness - r[t].roughness, r[s].metallic - r[t].metallic};
        for (float v : d) spread[p] = std::max(spread[p], v);
      }
  }
  std::vector<float> sorted = spread;
  std::sort(sorted.begin(), sorted.end());
  const float tolerance = sorted[48];  // about half the pixels on each side
  auto is_full = [&](int x, int y) { return x == 5 || x == 6 || spread[size_t(y) * 12 + x] > tolerance; };
  size_t want = 0;
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 12; ++x) want += is_full(x, y);
  MapRenderCounts counts;
  const MaterialMaps adaptive = render(scene, sixteen_samples(), 4, &counts, tolerance);
  EXPECT_EQ(counts.full_pixels, want);
  EXPECT_GT(want, 30u);
  EXPECT_LT(want, 80u);
  expect_pixels(adaptive, render(scene, sixteen_samples(), 0), render(scene, probe, 0), is_full);
}

TEST(AdaptiveMaterialMaps, NoProbesOrAsManyAsTheSamplesIsTheFullRender) {
  const auto owned = plane_scene(0.25f, 2.5f);
  const Scene& scene = *owned;
  const MaterialMaps full = render(scene, sixteen_samples(), 0);
  for (int probes : {0, 16, 64}) {
    MapRenderCounts counts;
    const MaterialMaps m = render(scene, sixteen_samples(), probes, &counts);
    EXPECT_EQ(counts.full_pixels, counts.pixels) << probes;
    EXPECT_EQ(m.views[0].albedo.data, full.views[0].albedo.data) << probes;
  }
}

TEST(AdaptiveMaterialMaps, TheProbesHaveAStreamOfTheirOwn) {
  const SubpixelSampling probe = probe_sampling(sixteen_samples(), 4);
  EXPECT_EQ(probe.spp, 4);
  EXPECT_EQ(probe.pattern, sixteen_samples().pattern);
  EXPECT_NE(probe.seed, sixteen_samples().seed);
}

}  // namespace
}  // namespace iif
