#include "export/emission_map.h"

#include <unordered_map>

#include <gtest/gtest.h>

#include "render/test_meshes.h"

namespace iif {
namespace {

// The map as it was before it traced only the emitters' footprints: every pixel's sub-pixel rays.
Image emission_map_every_pixel(const RayScene& rays, const Camera& camera, const SubpixelSampling& sampling,
                               size_t view, const Emitters& emitters) {
  std::unordered_map<uint32_t, Vec3f> radiance;
  for (size_t i = 0; i < emitters.triangles.size(); ++i) radiance[emitters.triangles[i]] = emitters.radiance[i];
  Image out(camera.width, camera.height, 3, 0.0f);
  trace_view_rows(rays, camera, sampling, view, [&](int y, const GSample* row) {
    for (int x = 0; x < camera.width; ++x) {
      Vec3f sum(0.0f);
      for (int s = 0; s < sampling.spp; ++s) {
        const GSample& g = row[size_t(x) * sampling.spp + s];
        auto it = g.valid() ? radiance.find(uint32_t(g.prim)) : radiance.end();
        if (it != radiance.end()) sum += it->second;
      }
      set_rgb(out, x, y, sum * (1.0f / float(sampling.spp)));
    }
  });
  return out;
}

// A room (box seen from inside) with a ceiling panel, a lamp box in front of a wall and a panel
// behind the first camera; cameras inside it, one of them with the lamp at the image border.
TEST(EmissionMap, EqualsTheMapOfEveryPixelBitForBit) {
  Mesh m;
  test_meshes::add_box(m, {-3, -3, -3}, {3, 3, 3}, 0);
  const uint32_t panel = test_meshes::add_quad(m, {-0.5f, -2.95f, 0.5f}, {1, 0, 0}, {0, 0, 1}, 1);
  const uint32_t behind = test_meshes::add_quad(m, {-0.5f, 0, -2.9f}, {1, 0, 0}, {0, 1, 0}, 2);
  const size_t lamp0 = m.triangles.size();
  test_meshes::add_box(m, {1.2f, 0.5f, 1.8f}, {1.8f, 1.1f, 2.4f}, 3);
  Emitters em;
  for (uint32_t t : {panel, panel + 1, behind, behind + 1}) {
    em.triangles.push_back(t);
    em.radiance.push_back({5.0f + float(t), 4.0f, 3.0f});
  }
  for (size_t t = lamp0; t < m.triangles.size(); ++t) {
    em.triangles.push_back(uint32_t(t));
    em.radiance.push_back({1.0f, 2.0f, 0.5f * float(t - lamp0)});
  }
  RayScene rays(m);
  const std::vector<Camera> cams = {test_meshes::look_at({0, 0, -1}, {0, -1, 2}, {0, -1, 0}, 40, 30, 1.4f),
                                    test_meshes::look_at({-2, 1, 0}, {1.9f, 0.6f, 2.0f}, {0, -1, 0}, 36, 24, 1.0f),
                                    test_meshes::look_at({0, 2, 2.5f}, {0, 0, -2}, {0, -1, 0}, 32, 32, 1.8f)};
  SubpixelSampling sampling;
  sampling.spp = 16;
  sampling.seed = 9;
  double lit = 0;
  for (size_t v = 0; v < cams.size(); ++v) {
    const Image got = EmissionMapper(rays, em).render(cams[v], sampling, v);
    const Image want = emission_map_every_pixel(rays, cams[v], sampling, v, em);
    ASSERT_EQ(got.data.size(), want.data.size());
    for (size_t i = 0; i < got.data.size(); ++i) {
      ASSERT_EQ(got.data[i], want.data[i]) << "view " << v << " value " << i;
      lit += want.data[i] > 0;
    }
  }
  EXPECT_GT(lit, 100);  // the emitters are in view
  // No emitters: an all-zero map, without a ray.
  const Emitters no_emitters;
  const Image none = EmissionMapper(rays, no_emitters).render(cams[0], sampling, 0);
  for (float x : none.data) ASSERT_EQ(x, 0.0f);
}

}  // namespace
}  // namespace iif
