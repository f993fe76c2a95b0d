#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <vector>

#include "core/rng.h"
#include "fusion/analytic_field_test_util.h"
#include "fusion/baked_materials.h"
#include "relight/emitter_edit.h"
#include "render/path_tracer.h"
#include "render/ray_scene.h"
#include "render/test_meshes.h"

namespace iif {
namespace {

// Constant material per object, as field and as a plain MaterialSource.
class ConstantField final : public MaterialField {
 public:
  explicit ConstantField(float albedo) : albedo_(albedo) {}
  void query(int, const Vec3f*, const int32_t*, size_t n, MaterialSample* out) const override {
    for (size_t i = 0; i < n; ++i) {
      out[i] = MaterialSample{};
      out[i].albedo = Vec3f(albedo_);
      out[i].roughness = 1.0f;
    }
  }
  std::string kind() const override { return "test_constant"; }
  void serialize(Writer& w) const override { w.str(kind()); }

 private:
  float albedo_;
};
class ConstantSource final : public MaterialSource {
 public:
  explicit ConstantSource(float albedo) : albedo_(albedo) {}
  BrdfParams at(const Vec3f&, uint32_t, int32_t) const override {
    BrdfParams p;
    p.albedo = Vec3f(albedo_);
    p.roughness = 1.0f;
    p.metallic = 0.0f;
    return p;
  }

 private:
  float albedo_;
};

Mesh floor_mesh() {
  Mesh m;
  test_meshes::add_quad(m, {-20, -20, 0}, {40, 0, 0}, {0, 40, 0}, 0);
  return m;
}

// Mean radiance of the floor point at the origin, seen along a slanted ray (diffuse: any view).
Vec3f radiance_at_origin(const EditedLighting& lit, const MaterialSource& mats, int samples) {
  RayScene rays(lit.mesh);
  PathTracer pt(rays, mats, lit.emitters);
  PathTracerOptions o;
  o.max_depth = 1;  // direct light only: the floor sees nothing else
  Vec3f eye{3, 0, 2};
  Ray r{eye, normalize(Vec3f(0, 0, 0) - eye)};
  Vec3f sum(0.0f);
  for (int i = 0; i < samples; ++i) sum += pt.radiance(r, o, uint64_t(i));
  return sum / float(samples);
}

TEST(Relight, PointLightGivesInverseSquareIrradiance) {
  Mesh m = floor_mesh();
  const float h = 1.5f, I = 2.0f, rho = 0.5f;
  auto edits = parse_emitter_edits(
      nlohmann::json::parse(R"([{"op": "point_light", "position": [0, 0, 1.5], "intensity": [2, 2, 2], "radius": 0.01}])"), m, Emitters{});
  EditedLighting lit = apply_emitter_edits(m, Emitters{}, edits);
  EXPECT_EQ(lit.mesh.num_objects(), 2u);
  EXPECT_EQ(lit.emitters.triangles.size(), 320u);
  ConstantField field(rho);
  BakedMaterials mats(m, field);
  Vec3f L = radiance_at_origin(lit, mats, 40000);  // NEE std error ~0.5%
  // Reference: f(wo, wi) I cos / h^2 with wi straight up (the BRDF has a small specular part).
  BrdfParams b;
  b.albedo = Vec3f(rho);
  b.roughness = 1.0f;
  b.metallic = 0.0f;
  float want = brdf_eval(b, {0, 0, 1}, normalize(Vec3f(3, 0, 2)), {0, 0, 1}).x * I / (h * h);
  EXPECT_NEAR(L.x, want, 0.02f * want);
  EXPECT_NEAR(L.z, want, 0.02f * want);
}

// Outgoing radiance at the origin (normal +z) towards `eye` from a parallelogram light
// p0 + s e1 + t e2 of radiance Le: midpoint quadrature of f(wo, wi) Le cos_i cos_l / d^2 dA.
// Independent of the path tracer (only the BRDF evaluation is shared).
double quadrature_radiance(const BrdfParams& m, Vec3f eye, Vec3f p0, Vec3f e1, Vec3f e2, double Le) {
  const int n = 400;
  Vec3f nrm{0, 0, 1}, wo = normalize(eye);
  Vec3f ln = normalize(cross(e1, e2));
  double dA = length(cross(e1, e2)) / double(n * n), sum = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      Vec3f q = p0 + e1 * ((i + 0.5f) / n) + e2 * ((j + 0.5f) / n);
      float d2 = dot(q, q);
      Vec3f wi = q / std::sqrt(d2);
      double cos_l = std::abs(dot(ln, wi));
      sum += double(brdf_eval(m, nrm, wo, wi).y) * Le * wi.z * cos_l / d2 * dA;
    }
  return sum;
}

TEST(Relight, AreaLightMatchesQuadratureOfTheBrdf) {
  Mesh m = floor_mesh();
  auto edits = parse_emitter_edits(nlohmann::json::parse(
      R"([{"op": "area_light", "center": [0.3, 0.1, 1.0], "normal": [0, 0, -1], "size": [1.0, 0.6], "radiance": [4, 4, 4]}])"), m, Emitters{});
  EditedLighting lit = apply_emitter_edits(m, Emitters{}, edits);
  ASSERT_EQ(lit.emitters.triangles.size(), 2u);
  std::vector<Vec3f> c;
  for (uint32_t v = 4; v < 8; ++v) c.push_back(lit.mesh.positions[v]);
  EXPECT_NEAR(length(c[1] - c[0]) * length(c[3] - c[0]), 0.6f, 1e-5f);
  EXPECT_NEAR(normalize(cross(c[1] - c[0], c[2] - c[0])).z, -1.0f, 1e-6f);  // faces `normal`
  ConstantSource mats(0.5f);
  Vec3f L = radiance_at_origin(lit, mats, 20000);
  double want = quadrature_radiance(mats.at({}, 0, 0), Vec3f(3, 0, 2), c[0], c[1] - c[0], c[3] - c[0], 4.0);
  EXPECT_NEAR(L.y, want, 0.01 * want);
}

struct BoxRoom {
  Mesh mesh;
  Emitters emitters;
  Camera camera;
  BoxRoom() {
    test_meshes::add_box(mesh, {-1, -1, 0}, {1, 1, 2}, 0);         // the room
    uint32_t t = test_meshes::add_quad(mesh, {-0.3f, -0.3f, 1.95f}, {0, 0.6f, 0}, {0.6f, 0, 0}, 1);  // panel
    test_meshes::add_box(mesh, {-0.4f, -0.2f, 0}, {0.2f, 0.4f, 0.5f}, 2);  // a crate
    emitters.triangles = {t, t + 1};
    emitters.radiance = {Vec3f(5, 4, 3), Vec3f(5, 4, 3)};
    camera = test_meshes::look_at({0.8f, -0.8f, 1.2f}, {0, 0, 0.4f}, {0, 0, 1}, 24, 18, 1.3f);
  }
};

Image render(const Mesh& mesh, const MaterialSource& mats, const Emitters& em, const Camera& cam, uint64_t seed) {
  RayScene rays(mesh);
  PathTracer pt(rays, mats, em);
  PathTracerOptions o;
  o.spp = 64;
  o.max_depth = 3;
  o.seed = seed;
  return pt.render(cam, o);
}

double rmse(const Image& a, const Image& b) {
  double s = 0;
  for (size_t i = 0; i < a.data.size(); ++i) s += double(a.data[i] - b.data[i]) * (a.data[i] - b.data[i]);
  return std::sqrt(s / double(a.data.size()));
}
double mean(const Image& a) {
  double s = 0;
  for (float v : a.data) s += v;
  return s / double(a.data.size());
}

TEST(Relight, UnchangedEmittersReproduceTheOriginalRender) {
  BoxRoom room;
  ConstantSource truth(0.6f);
  ConstantField field(0.6f);
  BakedMaterials baked(room.mesh, field);
  EditedLighting lit = apply_emitter_edits(room.mesh, room.emitters, {});
  EXPECT_EQ(lit.mesh.triangles.size(), room.mesh.triangles.size());
  Image reference = render(room.mesh, truth, room.emitters, room.camera, 1);
  Image same_seed = render(lit.mesh, baked, lit.emitters, room.camera, 1);
  EXPECT_LT(rmse(reference, same_seed), 1e-5);  // same paths, same materials: the same image
  // Another seed: the difference is Monte-Carlo noise, as between two references.
  Image other = render(lit.mesh, baked, lit.emitters, room.camera, 2);
  Image reference3 = render(room.mesh, truth, room.emitters, room.camera, 3);
  EXPECT_LT(rmse(reference, other), 1.5 * rmse(reference, reference3));
  EXPECT_NEAR(mean(other), mean(reference), 0.03 * mean(reference));
}

TEST(Relight, ScalingAndSwitchingAreLinear) {
  BoxRoom room;
  ConstantSource mats(0.6f);
  auto scale = parse_emitter_edits(nlohmann::json::parse(R"([{"op": "scale", "object": 1, "factor": 2.5}])"), room.mesh, room.emitters);
  EditedLighting lit = apply_emitter_edits(room.mesh, room.emitters, scale);
  Image base = render(room.mesh, mats, room.emitters, room.camera, 4);
  Image scaled = render(lit.mesh, mats, lit.emitters, room.camera, 4);
  for (size_t i = 0; i < base.data.size(); ++i) EXPECT_NEAR(scaled.data[i], 2.5f * base.data[i], 1e-4f + 1e-5f * base.data[i]);
  auto off = parse_emitter_edits(nlohmann::json::parse(R"([{"op": "off", "role": "all"}])"), room.mesh, room.emitters);
  EditedLighting dark = apply_emitter_edits(room.mesh, room.emitters, off);
  EXPECT_TRUE(dark.emitters.empty());
  EXPECT_EQ(mean(render(dark.mesh, mats, dark.emitters, room.camera, 4)), 0.0);
  auto set = parse_emitter_edits(nlohmann::json::parse(R"([{"op": "set", "object": "object1", "radiance": [1, 0, 0]}])"), room.mesh, room.emitters);
  EditedLighting red = apply_emitter_edits(room.mesh, room.emitters, set);
  EXPECT_EQ(red.emitters.radiance[0], Vec3f(1, 0, 0));
}

TEST(Relight, RolesSelectObjectsByEmittedPower) {
  BoxRoom room;
  // A second, dimmer emitter: the crate's first two triangles (object 2).
  uint32_t crate = 0;
  while (room.mesh.object_id[crate] != 2) ++crate;
  room.emitters.triangles.push_back(crate);
  room.emitters.radiance.push_back(Vec3f(0.1f, 0.1f, 0.1f));
  auto parse = [&](const char* text, const Emitters& em) {
    return parse_emitter_edits(nlohmann::json::parse(text), room.mesh, em);
  };
  EXPECT_EQ(parse(R"([{"op": "off", "role": "brightest_emitter"}])", room.emitters)[0].object, 1);
  EXPECT_EQ(parse(R"([{"op": "off", "role": "dimmest_emitter"}])", room.emitters)[0].object, 2);
  // Making the crate's light brighter than the panel's power flips the ranking.
  Emitters bright = room.emitters;
  bright.radiance.back() = Vec3f(1e4f);
  EXPECT_EQ(parse(R"([{"op": "off", "role": "brightest_emitter"}])", bright)[0].object, 2);

  // Switching the brightest off leaves only the crate's triangle lit.
  EditedLighting lit = apply_emitter_edits(room.mesh, room.emitters, parse(R"([{"op": "off", "role": "brightest_emitter"}])", room.emitters));
  ASSERT_EQ(lit.emitters.triangles.size(), 1u);
  EXPECT_EQ(lit.emitters.triangles[0], crate);

  // No emitters: the role matches nothing, the edit is a no-op that says so.
  auto none = parse(R"([{"op": "scale", "role": "brightest_emitter", "factor": 3}])", Emitters{});
  EXPECT_EQ(none[0].object, EmitterEdit::kNoObject);
  EXPECT_NE(none[0].note.find("no emitter"), std::string::npos);
  EditedLighting same = apply_emitter_edits(room.mesh, room.emitters, none);
  EXPECT_EQ(same.emitters.radiance, room.emitters.radiance);
}

TEST(Relight, PositionsRelativeToTheBoundingBox) {
  BoxRoom room;  // bounds [-1, 1] x [-1, 1] x [0, 2]
  auto edits = parse_emitter_edits(nlohmann::json::parse(R"([
      {"op": "point_light", "position_in_bounds": [0.5, 0.25, 0.75], "intensity": [1, 1, 1]},
      {"op": "area_light", "center_in_bounds": [1, 0, 0.5], "normal": [-1, 0, 0], "size": 0.2, "radiance": [1, 1, 1]}])"),
      room.mesh, room.emitters);
  EXPECT_EQ(edits[0].center, Vec3f(0, -0.5f, 1.5f));
  EXPECT_EQ(edits[1].center, Vec3f(1, -1, 1));
  EXPECT_THROW(parse_emitter_edits(nlohmann::json::parse(
                   R"([{"op": "point_light", "position": [0, 0, 1], "position_in_bounds": [0, 0, 1], "intensity": [1, 1, 1]}])"),
                   room.mesh, room.emitters),
               std::invalid_argument);
}

TEST(Relight, BadEditsNameTheirEntry) {
  Mesh m = floor_mesh();
  auto expect_error = [&](const char* text, const std::string& path) {
    try {
      parse_emitter_edits(nlohmann::json::parse(text), m, Emitters{});
      ADD_FAILURE() << "accepted " << text;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
  };
  expect_error(R"([{"op": "scale", "object": 0, "factor": -1}])", "edits[0].factor");
  expect_error(R"([{"op": "off", "object": 0}, {"op": "off", "object": "sofa"}])", "edits[1].object");
  expect_error(R"([{"op": "explode"}])", "edits[0].op");
  expect_error(R"([{"op": "area_light", "center": [0,0,1], "normal": [0,0,0], "size": 1, "radiance": [1,1,1]}])",
               "edits[0].normal");
  expect_error(R"([{"op": "off", "object": 0, "colour": 1}])", "edits[0].colour");
  // Roles have their own key: never both, never a role name given as an object.
  expect_error(R"([{"op": "off", "object": 0, "role": "all"}])", "edits[0].object");
  expect_error(R"([{"op": "off", "object": "brightest_emitter"}])", "edits[0].object");
  expect_error(R"([{"op": "off", "role": "sofa"}])", "edits[0].role");
}

TEST(BakedMaterials, ReproducesASmoothFieldAndBlackensAddedGeometry) {
  Mesh m = testing_util::two_squares();
  testing_util::AnalyticField field;
  BakedMaterials baked(m, field);
  for (float x : {0.1f, 0.45f, 0.9f})
    for (float y : {0.2f, 0.7f}) {
      Vec3f p{x, y, 0};
      uint32_t prim = x > y ? 0 : 1;  // floor: (0,1,2) below the diagonal, (0,2,3) above
      BrdfParams b = baked.at(p, prim, 0);
      EXPECT_NEAR(b.albedo.x, x, 0.01f);  // linear field: bilinear lookup is exact up to texel edges
      EXPECT_NEAR(b.albedo.y, y, 0.01f);
      EXPECT_NEAR(b.roughness, 0.2f, 1e-6f);
    }
  EXPECT_NEAR(baked.at({1.5f, 0.2f, 0}, 2, 1).metallic, 1.0f, 1e-6f);
  BrdfParams added = baked.at({0, 0, 5}, 99, 7);
  EXPECT_EQ(added.albedo, Vec3f(0.0f));
}

// A field whose every texel differs from its neighbours, so that a lookup reading a texel the
// reachable-only bake left out (MaterialSample{}) would change the answer.
class SpeckledField final : public MaterialField {
 public:
  void query(int, const Vec3f* points, const int32_t*, size_t n, MaterialSample* out) const override {
    queried += n;
    for (size_t i = 0; i < n; ++i) {
      const float h = std::sin(12.9898f * points[i].x + 78.233f * points[i].y + 37.719f * points[i].z) * 43758.547f;
      const float f = h - std::floor(h);
      out[i].albedo = {0.2f + 0.7f * f, 0.9f - 0.6f * f, 0.5f};
      out[i].roughness = 0.1f + 0.8f * f;
      out[i].metallic = f;
    }
  }
  std::string kind() const override { return "test_speckled"; }
  void serialize(Writer& w) const override { w.str(kind()); }
  mutable std::atomic<size_t> queried{0};
};

TEST(BakedMaterials, BakingOnlyTheReachableTexelsChangesNoLookup) {
  Mesh m = testing_util::two_squares();
  m.positions.push_back({0.3f, 2.0f, 0.4f});  // a sliver and a tilted triangle
  m.positions.push_back({3.0f, 0.1f, 0.0f});
  m.triangles.push_back({3, 6, 2});
  m.triangles.push_back({4, 7, 5});
  m.object_id.insert(m.object_id.end(), {0, 1});
  SpeckledField field;
  AtlasOptions o;
  o.texel_budget = 20000;
  const BakedMaterials all(m, field, o, BakeTexels::all);
  const size_t all_queries = field.queried.exchange(0);
  const BakedMaterials reachable(m, field, o, BakeTexels::reachable);
  EXPECT_EQ(all_queries, size_t(all.texels()));
  EXPECT_LT(field.queried.load(), all_queries * 7 / 10);  // the large tiles lose ~40 %
  Pcg32 rng(3, 7);
  int compared = 0;
  for (uint32_t t = 0; t < m.triangles.size(); ++t) {
    const Vec3f p0 = m.positions[m.triangles[t][0]], p1 = m.positions[m.triangles[t][1]],
                p2 = m.positions[m.triangles[t][2]];
    std::vector<Vec3f> pts = {p0, p1, p2, (p1 + p2) * 0.5f, p1 + (p2 - p1) * 1e-3f, p2 + (p1 - p2) * 1e-3f,
                              p1 + (p2 - p1) * 1.000001f};  // corners, the hypotenuse, just beyond it
    for (int k = 0; k < 400; ++k) {
      float a = rng.uniform(), b = rng.uniform();
      if (a + b > 1.0f) a = 1.0f - a, b = 1.0f - b;
      if (k % 4 == 0) b = 1.0f - a;  // on the hypotenuse, as rounding puts it
      pts.push_back(p0 + (p1 - p0) * a + (p2 - p0) * b);
    }
    for (const Vec3f& p : pts) {
      const BrdfParams x = all.at(p, t, m.object_id[t]), y = reachable.at(p, t, m.object_id[t]);
      ASSERT_EQ(x.albedo, y.albedo) << "triangle " << t;
      ASSERT_EQ(x.roughness, y.roughness) << "triangle " << t;
      ASSERT_EQ(x.metallic, y.metallic) << "triangle " << t;
      ++compared;
    }
  }
  EXPECT_EQ(compared, 6 * 407);
}

}  // namespace
}  // namespace iif
