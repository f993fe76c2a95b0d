// Emitters on surfaces no view observes (ipt/emitter_columns.h + the sparsity prior of the linear
// solve): a closed room whose only light is hidden from every camera, and a room whose light is
// seen, both against an independent renderer (the render module's path tracer).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "ipt/emitter_columns.h"
#include "ipt/lighting_solve.h"
#include "render/path_tracer.h"
#include "render/test_meshes.h"

using namespace iif;
using namespace iif::ipt;

namespace {

struct ConstantMaterial : MaterialSource {
  BrdfParams p;
  BrdfParams at(const Vec3f&, uint32_t, int32_t) const override { return p; }
};

constexpr int32_t kPanel = 1;  // make_room's light panel under the ceiling
const Vec3f kTruth(3.0f, 2.5f, 2.0f);

std::vector<uint32_t> object_triangles(const Mesh& m, int32_t object) {
  std::vector<uint32_t> t;
  for (uint32_t i = 0; i < m.triangles.size(); ++i)
    if (m.object_id[i] == object) t.push_back(i);
  return t;
}

Emitters true_panel(const Mesh& mesh) {
  auto panel = object_triangles(mesh, kPanel);
  return Emitters{panel, std::vector<Vec3f>(panel.size(), kTruth)};
}

// Pixels of a camera at `eye` on a grid of targets over the plane y = target_y, with their
// radiance path-traced (one bounce, `n` samples) under the true lights (default: the panel):
// what a view would observe.
void add_view(const RayScene& rays, const Mesh& mesh, const ConstantMaterial& mat, const Vec3f& eye, float target_y,
              int grid, std::vector<ShadingPoint>& pts, std::vector<uint32_t>& seen, float half_x = 2.8f, float half_z = 3.8f,
              const Emitters* lights = nullptr) {
  const Emitters truth = lights ? *lights : true_panel(mesh);
  PathTracer pt(rays, mat, truth);
  PathTracerOptions opt;
  opt.spp = 1;
  opt.max_depth = 1;
  for (int i = 0; i < grid; ++i)
    for (int j = 0; j < grid; ++j) {
      Vec3f target{half_x * (2.0f * float(i) / float(grid - 1) - 1), target_y, half_z * (2.0f * float(j) / float(grid - 1) - 1)};
      Ray r{eye, normalize(target - eye)};
      Hit h = rays.intersect(r);
      if (!h.valid) continue;
      ShadingPoint p;
      p.position = eye + r.dir * h.t;
      p.normal = dot(h.ng, r.dir) < 0 ? h.ng : -h.ng;
      p.wo = -r.dir;
      p.brdf = mat.p;
      p.prim = int32_t(h.prim);
      Vec3f L(0);
      const int n = 1024;
      const uint64_t base = uint64_t(pts.size()) * n;
      for (int s = 0; s < n; ++s) L += pt.radiance(r, opt, base + uint64_t(s));
      p.observed = L / float(n);
      pts.push_back(p);
      seen[h.prim]++;
    }
}

// make_room(6) with one grey material, and what its views observe (add_view): the room of the
// tests below.
struct BoxRoom {
  Mesh mesh = test_meshes::make_room(6);
  RayScene rays{mesh};
  ConstantMaterial mat = [] {
    ConstantMaterial m;
    m.p = BrdfParams{Vec3f(0.6f, 0.5f, 0.4f), 0.7f, 0.0f};
    return m;
  }();
  std::vector<ShadingPoint> pts;
  std::vector<uint32_t> seen = std::vector<uint32_t>(mesh.triangles.size(), 0);
};

struct Solved {
  std::vector<Vec3f> le;  // per column
  SolveColumns cols;
  std::vector<UnobservedGroup> groups;
};

// The lighting node's linear round, less detection: singles (seen emitters) + never-observed
// pieces, transport with the empty SLF (the observations are direct light only), relaxed solve.
Solved solve_room(const Mesh& mesh, const RayScene& rays, const std::vector<ShadingPoint>& pts,
                  const std::vector<uint32_t>& seen, const std::vector<uint32_t>& singles, bool unobserved) {
  Solved s;
  if (unobserved) s.groups = unobserved_groups(mesh, seen, 4);
  s.cols = make_columns(mesh, singles, {}, false, s.groups, {});
  EmitterGeometry em(mesh, s.cols.triangles, s.cols.light_weights(mesh, 0.25f));
  auto slf = SurfaceLightField::from_points({}, {}, 8, Vec3f(-4), 8);
  TransportMatrix T =
      merge_columns(build_transport(rays, em, *slf, pts, 256, 7), s.cols.column_of, s.cols.smoothing_groups());
  LightingOptions o;
  o.ldr = false;
  o.sparsity = 0.01;
  for (int32_t g : s.cols.column_group) o.penalised.push_back(g >= 0);
  std::vector<uint8_t> active(s.cols.columns(), 1);
  auto sig = emitter_signal(T);
  for (size_t c = 0; c < active.size(); ++c) active[c] = sig[c] > 0;
  SolveStats st;
  s.le = solve_linear_relaxed(T, pts, o, active, nullptr, &st);
  EXPECT_TRUE(st.converged);
  return s;
}

double mean(const Vec3f& v) { return (double(v.x) + v.y + v.z) / 3.0; }

double panel_area(const Mesh& mesh) {
  double a = 0;
  for (uint32_t t : object_triangles(mesh, kPanel)) a += triangle_area(mesh, t);
  return a;
}

}  // namespace

// Welded pieces: make_room repeats each box corner per face, yet a box's never-seen faces are one
// piece; the pieces of one object beyond the cap join the last; seen triangles are never candidates.
TEST(UnobservedEmitters, GroupsArePiecesOfOneObject) {
  Mesh mesh = test_meshes::make_room(2);
  std::vector<uint32_t> seen(mesh.triangles.size(), 0);
  for (uint32_t t : object_triangles(mesh, 0)) seen[t] = t % 4 == 0;  // some of the shell's triangles seen
  auto groups = unobserved_groups(mesh, seen, 4);
  size_t total = 0;
  for (const auto& g : groups) {
    for (uint32_t t : g.triangles) {
      EXPECT_EQ(seen[t], 0u);
      EXPECT_EQ(mesh.object_id[t], g.object);
    }
    double a = 0;
    for (uint32_t t : g.triangles) a += triangle_area(mesh, t);
    EXPECT_NEAR(g.area, a, 1e-4 * a);
    total += g.triangles.size();
  }
  size_t unseen = 0;
  for (uint32_t c : seen) unseen += c == 0;
  EXPECT_EQ(total, unseen);
  // One piece each for the panel and the two boxes (all unseen, corners welded), the shell's
  // triangles (a box too: its faces touch at the corners) in one piece.
  std::map<int32_t, int> per_object;
  for (const auto& g : groups) per_object[g.object]++;
  EXPECT_EQ(per_object[kPanel], 1);
  EXPECT_EQ(per_object[2], 1);
  EXPECT_EQ(per_object[3], 1);
  EXPECT_EQ(per_object[0], 1);
  // Two separate quads of one object, a cap of 1: one group holding both.
  Mesh two;
  test_meshes::add_quad(two, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0);
  test_meshes::add_quad(two, {5, 0, 0}, {1, 0, 0}, {0, 2, 0}, 0);
  std::vector<uint32_t> none(4, 0);
  EXPECT_EQ(unobserved_groups(two, none, 4).size(), 2u);
  auto capped = unobserved_groups(two, none, 1);
  ASSERT_EQ(capped.size(), 1u);
  EXPECT_EQ(capped[0].triangles.size(), 4u);
  EXPECT_NEAR(capped[0].area, 3.0f, 1e-5f);
  // merge_columns sums the merged columns' transport.
  auto cols = make_columns(two, {0, 1}, {}, true, {}, {});
  EXPECT_EQ(cols.columns(), 1u);
  TransportMatrix T;
  T.emitters = 2;
  T.indirect = {Vec3f(0.5f)};
  T.col = {0, 1};
  T.val = {Vec3f(1, 2, 3), Vec3f(4, 5, 6)};
  T.row_ptr = {0, 2};
  TransportMatrix M = merge_columns(T, cols.column_of, cols.column_object);
  ASSERT_EQ(M.col.size(), 1u);
  EXPECT_EQ(M.val[0].x, 5.0f);
  EXPECT_EQ(M.val[0].z, 9.0f);
  EXPECT_THROW(make_columns(two, {0}, {}, false, unobserved_groups(two, none, 4), {}), std::invalid_argument);
}

// The closed room lit only by the ceiling panel, which no view sees (two cameras under the
// ceiling looking down at the floor and the boxes): the panel's never-observed piece must carry
// the light, its power within 20 % of the truth, and the other never-observed surfaces (the
// shell's ceiling and walls, the boxes' unseen faces) next to none of it.
TEST(UnobservedEmitters, HiddenPanelIsFoundWithItsPower) {
  BoxRoom room;
  auto& [mesh, rays, mat, pts, seen] = room;
  add_view(rays, mesh, mat, {0.3f, -1.3f, -3.5f}, 1.5f, 14, pts, seen);
  add_view(rays, mesh, mat, {-0.5f, -1.3f, 3.5f}, 1.5f, 14, pts, seen);
  for (uint32_t t : object_triangles(mesh, kPanel)) ASSERT_EQ(seen[t], 0u) << "the panel must be hidden";
  Solved s = solve_room(mesh, rays, pts, seen, {}, true);
  double panel_power = 0, other_power = 0;
  for (size_t c = 0; c < s.cols.columns(); ++c) {
    const UnobservedGroup& g = s.groups[size_t(s.cols.column_group[c])];
    const double p = mean(s.le[c]) * g.area;
    (g.object == kPanel ? panel_power : other_power) += p;
    std::printf("piece of object %d (%zu triangles, %.2f m^2): power %.3f\n", g.object, g.triangles.size(), double(g.area), p);
  }
  const double truth = mean(kTruth) * panel_area(mesh);
  EXPECT_NEAR(panel_power / truth, 1.0, 0.2);
  EXPECT_LT(other_power, 0.1 * truth);
  // The same data without the never-observed candidates has nothing to solve for: the published
  // solve (docs/method.md §6.5) sees no emitter at all, so everything the floor receives is
  // unexplained.
}

// The room of the test above, beside a second light that the views see and a bracket reads: a
// box face next to the floor. The readings are weighed as measurements (ShadingPoint::
// reading_weight), thousands of times an image pixel; they must pin their own light and leave the
// hidden panel to be found as before (issue 13's room: a wall panel seen, the main light not).
TEST(UnobservedEmitters, HiddenPanelIsFoundBesideALightABracketReads) {
  BoxRoom room;
  auto& [mesh, rays, mat, pts, seen] = room;
  const Vec3f eye0{0.3f, -1.3f, -3.5f}, eye1{-0.5f, -1.3f, 3.5f};
  add_view(rays, mesh, mat, eye0, 1.5f, 14, pts, seen);  // which box faces the views see
  uint32_t lamp = 0;
  for (uint32_t t = 0; t < mesh.triangles.size(); ++t)
    if (mesh.object_id[t] == 2 && rays.triangle_normal(t).y == 0 && seen[t] > seen[lamp]) lamp = t;
  ASSERT_GT(seen[lamp], 0u) << "a side face of box 2 must be seen";
  const Vec3f lamp_le(1.5f, 1.2f, 1.0f);
  Emitters lights = true_panel(mesh);
  lights.triangles.push_back(lamp);
  lights.radiance.push_back(lamp_le);
  pts.clear();
  std::fill(seen.begin(), seen.end(), 0u);
  add_view(rays, mesh, mat, eye0, 1.5f, 14, pts, seen, 2.8f, 3.8f, &lights);
  add_view(rays, mesh, mat, eye1, 1.5f, 14, pts, seen, 2.8f, 3.8f, &lights);
  for (uint32_t t : object_triangles(mesh, kPanel)) ASSERT_EQ(seen[t], 0u) << "the panel must be hidden";
  const auto& tri = mesh.triangles[lamp];
  for (int k = 0; k < 16; ++k) {  // a bracket's interior pixels on the lamp
    ShadingPoint sp;
    const float a = 0.2f + 0.03f * float(k % 4), b = 0.2f + 0.03f * float(k / 4);
    sp.position = mesh.positions[tri[0]] * (1 - a - b) + mesh.positions[tri[1]] * a + mesh.positions[tri[2]] * b;
    sp.wo = normalize(eye0 - sp.position);
    sp.normal = rays.triangle_normal(lamp);
    sp.prim = int32_t(lamp);
    sp.observed = lamp_le;
    sp.reading_weight = 4096;
    pts.push_back(sp);
  }
  Solved s = solve_room(mesh, rays, pts, seen, {lamp}, true);
  double panel_power = 0;
  Vec3f lamp_solved(0);
  for (size_t c = 0; c < s.cols.columns(); ++c) {
    if (s.cols.column_group[c] < 0) {
      lamp_solved = s.le[c];
      continue;
    }
    const UnobservedGroup& g = s.groups[size_t(s.cols.column_group[c])];
    if (g.object == kPanel) panel_power += mean(s.le[c]) * g.area;
  }
  const double truth = mean(kTruth) * panel_area(mesh);
  std::printf("hidden panel: power %.3f of %.3f; read lamp (%.3f, %.3f, %.3f)\n", panel_power, truth,
              double(lamp_solved.x), double(lamp_solved.y), double(lamp_solved.z));
  EXPECT_NEAR(panel_power / truth, 1.0, 0.2);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(lamp_solved[c], lamp_le[c], 0.05f * lamp_le[c]) << "channel " << c;
}

// The panel in view (a third camera looks up at it): the seen emitter explains the light, the
// never-observed candidates get next to no power and the panel's solved emission is the one
// solved without them, up to the transport's noise.
TEST(UnobservedEmitters, SeenPanelLeavesNothingToTheUnseen) {
  BoxRoom room;
  auto& [mesh, rays, mat, pts, seen] = room;
  add_view(rays, mesh, mat, {0.3f, -1.3f, -3.5f}, 1.5f, 14, pts, seen);
  add_view(rays, mesh, mat, {0.2f, 1.3f, 0.1f}, -1.5f, 8, pts, seen, 1.5f, 1.5f);  // sees the panel and the ceiling
  auto panel = object_triangles(mesh, kPanel);
  for (uint32_t t : panel) ASSERT_GT(seen[t], 0u) << "the panel must be seen";
  Solved with = solve_room(mesh, rays, pts, seen, panel, true);
  Solved without = solve_room(mesh, rays, pts, seen, panel, false);
  ASSERT_FALSE(with.groups.empty());
  double unseen_power = 0, with_power = 0, without_power = 0;
  for (size_t c = 0; c < with.cols.columns(); ++c) {
    if (with.cols.column_group[c] >= 0) {
      unseen_power += mean(with.le[c]) * with.groups[size_t(with.cols.column_group[c])].area;
    } else {
      with_power += mean(with.le[c]) * triangle_area(mesh, panel[c]);
    }
  }
  for (size_t c = 0; c < without.cols.columns(); ++c) without_power += mean(without.le[c]) * triangle_area(mesh, panel[c]);
  const double truth = mean(kTruth) * panel_area(mesh);
  std::printf("truth %.3f, seen panel %.3f (without the candidates %.3f), never-observed %.4f\n", truth, with_power,
              without_power, unseen_power);
  EXPECT_LT(unseen_power, 0.02 * truth);
  EXPECT_NEAR(with_power / without_power, 1.0, 0.03);
  EXPECT_NEAR(without_power / truth, 1.0, 0.05);
}
