#include "ipt/emitter_reflection.h"

#include <gtest/gtest.h>

#include "ipt/constant_field_testing.h"
#include "ipt/lighting_solve.h"
#include "ipt/transport_cache.h"
#include "render/test_meshes.h"

using namespace iif;
using namespace iif::ipt;
using iif::ipt::test_support::ConstantField;

namespace {


std::vector<uint32_t> object_triangles(const Mesh& m, int object) {
  std::vector<uint32_t> t;
  for (uint32_t i = 0; i < m.triangles.size(); ++i)
    if (object < 0 || m.object_id[i] == object) t.push_back(i);
  return t;
}

MaterialSample grey(const Vec3f& albedo, float metallic) {
  MaterialSample s;
  s.albedo = albedo;
  s.metallic = metallic;
  return s;
}

}  // namespace

// Inside the closed test room every cosine ray from the light panel hits a wall: with the SLF
// at Lc everywhere, each side reflects exactly k_d Lc, k_d = albedo (1 - metallic).
TEST(EmitterReflection, ClosedRoomOfConstantRadianceReflectsAlbedoTimesRadiance) {
  Mesh mesh = test_meshes::make_room(0);
  RayScene rays(mesh);
  EmitterGeometry em(mesh, object_triangles(mesh, 1));
  const Vec3f lc(0.4f, 0.3f, 0.2f);
  auto slf = SurfaceLightField::from_points({}, {}, 4, Vec3f(-5), 10);
  auto uniform = SurfaceLightField::from_points({{0, 0, 0}}, {lc}, 1, Vec3f(-5), 10);
  ConstantField field(grey(Vec3f(0.8f, 0.6f, 0.5f), 0.25f));
  EmitterReflection r = emitter_reflection(rays, em, *uniform, field, 64, 7);
  ASSERT_EQ(r.slf[0].size(), em.size());
  const Vec3f kd = Vec3f(0.8f, 0.6f, 0.5f) * 0.75f;
  for (int side = 0; side < 2; ++side)
    for (size_t e = 0; e < em.size(); ++e) {
      for (int c = 0; c < 3; ++c)  // the SLF keeps half floats
        EXPECT_NEAR(r.slf[size_t(side)][e][c], kd[c] * lc[c], 1e-3f * kd[c] * lc[c]) << side << " " << e;
      EXPECT_TRUE(r.from_emitters[size_t(side)][e].empty());  // a flat panel does not see itself
    }
  std::vector<Vec3f> le(em.size(), Vec3f(5, 4, 3));
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(r.outgoing(0, 1, le)[c], le[0][c] + kd[c] * lc[c], 1e-3f);
  EXPECT_TRUE(emitter_reflection(rays, em, *slf, field, 0, 7).empty());  // 0 samples: Le only
}

// When every triangle of the room emits, every ray lands on an emitter: no SLF part, and the
// weights of each side sum to k_d (each sample adds k_d / N to the emitter it hits).
TEST(EmitterReflection, EmitterToEmitterWeightsSumToAlbedo) {
  Mesh mesh = test_meshes::make_room(0);
  RayScene rays(mesh);
  EmitterGeometry em(mesh, object_triangles(mesh, -1));
  auto uniform = SurfaceLightField::from_points({{0, 0, 0}}, {Vec3f(1)}, 1, Vec3f(-5), 10);
  ConstantField field(grey(Vec3f(0.5f), 0.0f));
  EmitterReflection r = emitter_reflection(rays, em, *uniform, field, 32, 3);
  for (size_t e = 0; e < em.size(); ++e) {
    // The walls' outer sides look out of the room: only their inner side (and the panel's two) hit.
    Vec3f in_sum(0), out_sum(0);
    for (const auto& [f, w] : r.from_emitters[0][e]) in_sum += w;
    for (const auto& [f, w] : r.from_emitters[1][e]) out_sum += w;
    EXPECT_EQ(max_component(r.slf[0][e]), 0.0f);
    EXPECT_EQ(max_component(r.slf[1][e]), 0.0f);
    const float total = std::max(in_sum.x, out_sum.x);
    EXPECT_NEAR(total, 0.5f, 1e-5f) << "emitter " << e;
  }
}

// The solve's transport carries the reflection linearly: per sample that reaches emitter e on a
// side, the SLF part adds (path weight x reflection) to `indirect` and the emitter part adds
// (path weight x weight) to the reflected emitter's column. So with reflection R on one side
// only, indirect' - indirect = sum_e T_pe R exactly, and one side of the panel is never reached.
TEST(EmitterReflection, TransportAddsReflectionOfTheSideReached) {
  Mesh mesh = test_meshes::make_room(2);
  RayScene rays(mesh);
  auto tris = object_triangles(mesh, 1);
  EmitterGeometry em(mesh, tris);
  auto slf = SurfaceLightField::from_points({{0, 1.5f, 0}}, {Vec3f(0.05f)}, 4, Vec3f(-4), 8);
  std::vector<ShadingPoint> pts;
  for (int i = 0; i < 12; ++i) {
    ShadingPoint p;
    p.position = {-2.0f + 0.35f * float(i), 1.5f, -1.0f + 0.2f * float(i % 4)};
    p.normal = {0, -1, 0};
    p.wo = normalize(Vec3f(0.1f, -1, -0.2f));
    p.brdf = BrdfParams{Vec3f(0.6f), 0.7f, 0.0f};
    pts.push_back(p);
  }
  TransportMatrix plain = build_transport(rays, em, *slf, pts, 64, 5);
  const Vec3f R(0.3f, 0.2f, 0.1f);
  double reached[2] = {0, 0};
  for (int side = 0; side < 2; ++side) {
    EmitterReflection refl;
    for (int s = 0; s < 2; ++s) {
      refl.slf[size_t(s)].assign(em.size(), s == side ? R : Vec3f(0));
      refl.from_emitters[size_t(s)].assign(em.size(), {});
    }
    // Side `side` of emitter 0 also reflects emitter 1's light with weight 0.5.
    refl.from_emitters[size_t(side)][0] = {{1u, Vec3f(0.5f)}};
    TransportMatrix t = build_transport(rays, em, *slf, pts, 64, 5, &refl);
    ASSERT_EQ(t.rows(), plain.rows());
    for (size_t p = 0; p < pts.size(); ++p) {
      Vec3f expect = plain.indirect[p], t0(0), t1_plain(0), t1(0);
      for (uint64_t k = plain.row_ptr[p]; k < plain.row_ptr[p + 1]; ++k) {
        expect += plain.val[k] * R;
        if (plain.col[k] == 0) t0 = plain.val[k];
        if (plain.col[k] == 1) t1_plain = plain.val[k];
      }
      for (uint64_t k = t.row_ptr[p]; k < t.row_ptr[p + 1]; ++k)
        if (t.col[k] == 1) t1 = t.val[k];
      const Vec3f added = t.indirect[p] - plain.indirect[p];
      reached[side] += double(max_component(added));
      if (max_component(added) > 0) {
        for (int c = 0; c < 3; ++c) {
          EXPECT_NEAR(t.indirect[p][c], expect[c], 1e-5f * (1 + expect[c])) << "point " << p;
          EXPECT_NEAR(t1[c], t1_plain[c] + 0.5f * t0[c], 1e-6f * (1 + t1[c])) << "point " << p;
        }
      }
    }
  }
  // The floor points see the panel's downward side only.
  EXPECT_TRUE((reached[0] > 0) != (reached[1] > 0)) << reached[0] << " " << reached[1];
}

// The transport cache's incident light: a ray hitting an emitter on its normal's side carries
// radiance[e], on the other side back_radiance[e] (ray by ray and batched).
TEST(EmitterReflection, IncidentLightCarriesTheRadianceOfTheSideHit) {
  Mesh mesh;
  test_meshes::add_quad(mesh, {-1, -1, 0}, {2, 0, 0}, {0, 2, 0}, 0);
  RayScene rays(mesh);
  EmitterGeometry em(mesh, {0, 1});
  auto slf = SurfaceLightField::from_points({}, {}, 4, Vec3f(-4), 8);
  std::vector<Vec3f> front(2, Vec3f(1, 2, 3)), back(2, Vec3f(7, 8, 9));
  IncidentLight li(rays, em, front, *slf, {}, &back);
  const Vec3f n = rays.triangle_normal(0);
  const Vec3f on_normal_side = li(n * 2.0f + Vec3f(0.1f, 0.2f, 0), -n), other = li(-n * 2.0f + Vec3f(0.1f, 0.2f, 0), n);
  EXPECT_EQ(on_normal_side, front[0]);
  EXPECT_EQ(other, back[0]);
  Ray batch[2] = {Ray{n * 2.0f + Vec3f(0.1f, 0.2f, 0), -n}, Ray{-n * 2.0f + Vec3f(0.1f, 0.2f, 0), n}};
  Vec3f out[2];
  Pcg32 rng(1, 1);
  li.trace(batch, 2, out, rng);
  EXPECT_EQ(out[0], front[0]);
  EXPECT_EQ(out[1], back[0]);
  IncidentLight one_sided(rays, em, front, *slf);
  EXPECT_EQ(one_sided(-n * 2.0f + Vec3f(0.1f, 0.2f, 0), n), front[0]);
}
