#include "ipt/lighting_solve.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/rng.h"
#include "ipt/constant_field_testing.h"

#include "render/path_tracer.h"
#include "render/test_meshes.h"

using namespace iif;
using namespace iif::ipt;

namespace {

struct ConstantMaterial : MaterialSource {
  BrdfParams p;
  BrdfParams at(const Vec3f&, uint32_t, int32_t) const override { return p; }
};

// Light panel triangles of make_room: object 1.
std::vector<uint32_t> light_triangles(const Mesh& m) {
  std::vector<uint32_t> t;
  for (uint32_t i = 0; i < m.triangles.size(); ++i)
    if (m.object_id[i] == 1) t.push_back(i);
  return t;
}

// Floor points (y = 1.5, normal -y) seen from a camera near the ceiling, at kEye.
const Vec3f kEye{0.3f, -1.0f, -2.0f};
std::vector<ShadingPoint> floor_points(const RayScene& rays, const BrdfParams& mat, int n) {
  std::vector<ShadingPoint> pts;
  const Vec3f eye = kEye;
  for (int i = 0; i < n; ++i) {
    Vec3f target{-2.0f + 4.0f * float(i) / float(n - 1), 1.5f, -1.0f + 0.4f * float(i % 3)};
    Ray r{eye, normalize(target - eye)};
    Hit h = rays.intersect(r);
    if (!h.valid) continue;
    ShadingPoint p;
    p.position = eye + r.dir * h.t;
    p.normal = dot(h.ng, r.dir) < 0 ? h.ng : -h.ng;
    p.wo = -r.dir;
    p.brdf = mat;
    p.prim = int32_t(h.prim);
    pts.push_back(p);
  }
  return pts;
}

// make_room(4) lit by its panel at Le = (5, 4, 3), an empty SLF, one material everywhere, and
// floor points seen from kEye: the scene of the transport-against-path-tracer tests.
struct PanelRoom {
  Mesh mesh = test_meshes::make_room(4);
  RayScene rays{mesh};
  std::vector<uint32_t> tris = light_triangles(mesh);
  EmitterGeometry em{mesh, tris};
  std::vector<Vec3f> le = std::vector<Vec3f>(tris.size(), Vec3f(5, 4, 3));
  std::shared_ptr<SurfaceLightField> slf = SurfaceLightField::from_points({}, {}, 8, Vec3f(-4), 8);
  ConstantMaterial mat;
  std::vector<ShadingPoint> pts;
  explicit PanelRoom(const BrdfParams& material) {
    mat.p = material;
    pts = floor_points(rays, mat.p, 6);
  }
  // The path tracer's radiance at floor point p, N samples at max_depth `depth`.
  Vec3f path_traced(size_t p, int depth, int N) const {
    Emitters e{tris, le};
    PathTracer pt(rays, mat, e);
    PathTracerOptions opt;
    opt.spp = 1;
    opt.max_depth = depth;
    Vec3f sum(0);
    for (int s = 0; s < N; ++s) sum += pt.radiance(Ray{kEye, normalize(pts[p].position - kEye)}, opt, uint64_t(p) * N + s);
    return sum / float(N);
  }
};

TEST(LightingSolve, DimPruneIsRelativeToTheSeenEmittersOnly) {
  // A seen panel (radiance 9), a highlight that got a little emission (0.2), and a tiny hidden
  // piece at 4000: the panel survives, the highlight goes, the piece is the prior's to decide.
  std::vector<Vec3f> le = {{9, 8, 7}, {0.2f, 0.2f, 0.2f}, {4000, 3000, 2000}, {0, 0, 0}};
  std::vector<int32_t> group = {-1, -1, 0, -1};
  std::vector<uint8_t> active = {1, 1, 1, 0};
  EXPECT_EQ(prune_dim_emitters(le, group, 0.05f, active), 1u);
  EXPECT_EQ(active, (std::vector<uint8_t>{1, 0, 1, 0}));
  // A never-observed piece at 0 is not pruned here either.
  std::vector<uint8_t> again = {1, 1, 1, 1};
  le[2] = Vec3f(0);
  EXPECT_EQ(prune_dim_emitters(le, group, 0.05f, again), 2u);  // the highlight and the zero seen one
  EXPECT_EQ(again, (std::vector<uint8_t>{1, 0, 1, 0}));
  std::vector<uint8_t> short_active = {1};
  EXPECT_THROW(prune_dim_emitters(le, group, 0.05f, short_active), std::invalid_argument);
}

// The image rows of the closed-form tests: 50 HDR rows on column 0, y = 2 t plus noise (the
// column explains most of y); returns A = t.t, b = t.y and E = y.y.
struct ClosedFormSums {
  double A = 0, b = 0, E = 0;
};
ClosedFormSums add_closed_form_rows(TransportMatrix& T, std::vector<ShadingPoint>& pts) {
  ClosedFormSums s;
  Pcg32 rng(9);
  for (int p = 0; p < 50; ++p) {
    float t = 0.2f + rng.uniform();
    ShadingPoint sp;
    sp.observed = Vec3f(t * 2.0f + 0.5f * (rng.uniform() - 0.5f));
    pts.push_back(sp);
    T.col.push_back(0);
    T.val.push_back(Vec3f(t));
    T.row_ptr.push_back(T.col.size());
    T.indirect.push_back(Vec3f(0));
    T.sees_emitter.push_back(0);
    s.A += double(t) * t;
    s.b += double(t) * sp.observed.x;
    s.E += double(sp.observed.x) * sp.observed.x;
  }
  return s;
}

}  // namespace

// With an empty SLF, T * Le is the direct light at the point; the render module's path tracer
// with max_depth 1 computes the same quantity independently.
TEST(LightingSolve, TransportMatchesPathTracerDirectLight) {
  const PanelRoom room(BrdfParams{Vec3f(0.6f, 0.5f, 0.4f), 0.4f, 0.3f});
  ASSERT_GE(room.pts.size(), 5u);
  TransportMatrix T = build_transport(room.rays, room.em, *room.slf, room.pts, 4096, 1);
  for (size_t p = 0; p < room.pts.size(); ++p) {
    const Vec3f mine = T.radiance(p, room.le), ref = room.path_traced(p, 1, 8192);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(mine[c], ref[c], 0.03f * ref[c] + 1e-3f) << "point " << p << " ch " << c;
  }
}

// Surfaces no view saw (here: every surface, the SLF is empty). Without materials their rays
// return 0 and T * Le is the direct light only; with them, each such ray carries that surface's
// diffuse reflection of the emitters, so T * Le gains the second bounce. Checked against the
// path tracer: the gain equals its depth-2 minus depth-1 radiance. The room's material is rough
// and dielectric, so the diffuse model leaves out only the second surface's specular lobe
// (measured: the gain comes out 5-13 % under the path tracer's, more at grazing points): 15 %
// tolerance, where a factor pi or a missing cosine would be off by 3x or more.
TEST(LightingSolve, UnseenSurfacesReflectTheEmittersOnceMore) {
  const PanelRoom room(BrdfParams{Vec3f(0.6f, 0.5f, 0.4f), 1.0f, 0.0f});
  const test_support::ConstantField field(test_support::constant_sample(room.mat.p.albedo, 1.0f, 0.0f));
  ASSERT_GE(room.pts.size(), 5u);
  const TransportMatrix direct = build_transport(room.rays, room.em, *room.slf, room.pts, 4096, 1);
  const TransportMatrix both = build_transport(room.rays, room.em, *room.slf, room.pts, 4096, 1, nullptr, &field);
  EXPECT_FALSE(direct.unseen_modelled);
  EXPECT_TRUE(both.unseen_modelled);
  EXPECT_GT(both.indirect_rays, 0u);
  EXPECT_EQ(both.indirect_unseen_rays, both.indirect_rays);  // nothing was seen
  for (size_t p = 0; p < room.pts.size(); ++p) {
    const Vec3f one = room.path_traced(p, 1, 16384), two = room.path_traced(p, 2, 16384);
    const Vec3f ref_gain = two - one, gain = both.radiance(p, room.le) - direct.radiance(p, room.le);
    for (int c = 0; c < 3; ++c) {
      ASSERT_GT(ref_gain[c], 0.01f * one[c]) << "premise: the second bounce matters";
      EXPECT_NEAR(gain[c], ref_gain[c], 0.15f * ref_gain[c] + 5e-4f) << "point " << p << " ch " << c;
    }
  }
}

// Observations made from the transport itself: both solvers recover the emission.
TEST(LightingSolve, LinearAndIterativeRecoverEmission) {
  Mesh mesh = test_meshes::make_room(4);
  RayScene rays(mesh);
  auto tris = light_triangles(mesh);
  EmitterGeometry em(mesh, tris);
  std::vector<Vec3f> truth(tris.size(), Vec3f(3, 2.5f, 2));
  std::vector<Vec3f> slf_pts{{0, 1.5f, 0}}, slf_val{{0.05f, 0.05f, 0.05f}};
  auto slf = SurfaceLightField::from_points(slf_pts, slf_val, 4, Vec3f(-4), 8);
  auto pts = floor_points(rays, BrdfParams{Vec3f(0.5f), 0.8f, 0.0f}, 40);
  TransportMatrix T = build_transport(rays, em, *slf, pts, 64, 3);
  LightingOptions o;
  o.ldr = true;
  for (size_t p = 0; p < pts.size(); ++p) {
    Vec3f L = T.radiance(p, truth);
    pts[p].exposure = 1;
    for (int c = 0; c < 3; ++c) pts[p].observed[c] = o.crf.apply(c, L[c]);
  }
  std::vector<uint8_t> active(tris.size(), 1);
  auto lin = solve_linear(T, pts, o, active);
  for (size_t e = 0; e < tris.size(); ++e)
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(lin[e][c], truth[e][c], 0.05f * truth[e][c]);
  EXPECT_LT(lighting_loss(T, pts, lin, o), 1e-5);
  o.iterations = 400;
  std::vector<double> curve;
  auto it = solve_iterative(T, pts, o, active, std::vector<Vec3f>(tris.size(), Vec3f(1)), &curve);
  EXPECT_LT(curve.back(), curve.front());
  EXPECT_LT(lighting_loss(T, pts, it, o), 1e-4);
  auto sig = emitter_signal(T);
  for (double s : sig) EXPECT_GT(s, 0);
}

// Floor pixels whose blue reads 30 % high (a prior albedo tinted by the light, as the solve sees
// it) pull the panel's blue up by that much. A bracket six stops short reads the panel itself
// below the clip: weighed by its own (exposure CRF')^2 alone those few readings would count ~4000x
// less than the floor; with reading_weight = (median / exposure)^2 they are the measurement they
// are, and the panel's colour comes back within 5 %. A reading whose triangle is no emitter of the
// transport (a floor point flagged as one) is left out: its row is empty and moves nothing.
TEST(LightingSolve, ABracketsReadingOfAnEmitterIsAMeasurement) {
  Mesh mesh = test_meshes::make_room(4);
  RayScene rays(mesh);
  auto tris = light_triangles(mesh);
  EmitterGeometry em(mesh, tris);
  const std::vector<Vec3f> truth(tris.size(), Vec3f(3, 2.5f, 2));
  auto slf = SurfaceLightField::from_points({}, {}, 4, Vec3f(-4), 8);
  auto pts = floor_points(rays, BrdfParams{Vec3f(0.5f), 0.8f, 0.0f}, 60);
  const size_t floor = pts.size();
  const float bracket = 1.0f / 64;
  for (int rep = 0; rep < 4; ++rep)  // the panel's own pixels, from below, in the bracket
    for (uint32_t t : tris) {
      const auto& tri = mesh.triangles[t];
      ShadingPoint sp;
      sp.position = (mesh.positions[tri[0]] + mesh.positions[tri[1]] + mesh.positions[tri[2]]) / 3.0f;
      sp.wo = normalize(kEye - sp.position);
      sp.normal = dot(rays.triangle_normal(t), sp.wo) >= 0 ? rays.triangle_normal(t) : -rays.triangle_normal(t);
      sp.prim = int32_t(t);
      sp.exposure = bracket;
      sp.reading_weight = 4096;  // reading_weight(1, 1/64)
      pts.push_back(sp);
    }
  ShadingPoint stray = pts[0];  // a floor pixel flagged as a reading, with an absurd value
  stray.reading_weight = 4096;
  pts.push_back(stray);
  TransportMatrix T = build_transport(rays, em, *slf, pts, 64, 3);
  LightingOptions o;
  o.ldr = true;
  for (size_t p = 0; p < pts.size(); ++p) {
    const Vec3f L = T.radiance(p, truth);
    const Vec3f tint = p < floor ? Vec3f(1, 1, 1.3f) : Vec3f(1);
    for (int c = 0; c < 3; ++c) pts[p].observed[c] = o.crf.apply(c, std::min(1.0f, pts[p].exposure * L[c] * tint[c]));
  }
  pts.back().observed = Vec3f(0.0f);
  ASSERT_TRUE(T.sees_emitter[floor]);
  ASSERT_FALSE(T.sees_emitter[0]);
  EXPECT_EQ(T.row_ptr[pts.size()], T.row_ptr[pts.size() - 1]) << "the stray reading's row is empty";
  std::vector<uint8_t> active(tris.size(), 1);
  const std::vector<ShadingPoint> floor_only(pts.begin(), pts.begin() + long(floor));
  const TransportMatrix Tf = build_transport(rays, em, *slf, floor_only, 64, 3);
  const auto biased = solve_linear(Tf, floor_only, o, active);
  EXPECT_GT(biased[0].z, 1.2f * truth[0].z) << "premise: the floor alone takes the tint into the light";
  const auto solved = solve_linear(T, pts, o, active);
  for (size_t e = 0; e < tris.size(); ++e)
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(solved[e][c], truth[e][c], 0.05f * truth[e][c]) << "emitter " << e << " ch " << c;
  // Unweighted (reading_weight 1 would still flag them as readings; 0 makes them plain rows) the
  // bracket's rows are lost among the floor's.
  auto plain = pts;
  for (auto& p : plain) p.reading_weight = 0;
  plain.pop_back();
  const TransportMatrix Tp = build_transport(rays, em, *slf, plain, 64, 3);
  EXPECT_GT(solve_linear(Tp, plain, o, active)[0].z, 1.15f * truth[0].z);
}

// A bracket's readings of a light are weighed as measurements (thousands of times an image
// pixel) and carry its radiance, so counted into the sparsity prior's energy they would outweigh
// every image row and switch off a never-observed piece the images need. The prior, the ridge and
// the smoothing are therefore at the images' scale: the penalised column of the closed-form test
// above, beside a second, read emitter, comes out as it does alone.
TEST(LightingSolve, ReadingsLeaveThePriorAtTheImagesScale) {
  TransportMatrix T;
  T.emitters = 2;
  std::vector<ShadingPoint> pts;
  const auto [A, b, E] = add_closed_form_rows(T, pts);
  for (int p = 0; p < 20; ++p) {  // readings of emitter 1 at radiance 40
    ShadingPoint sp;
    sp.observed = Vec3f(40.0f);
    sp.reading_weight = 4096;
    pts.push_back(sp);
    T.col.push_back(1);
    T.val.push_back(Vec3f(1));
    T.row_ptr.push_back(T.col.size());
    T.indirect.push_back(Vec3f(0));
    T.sees_emitter.push_back(1);
  }
  LightingOptions o;
  o.ldr = false;
  o.penalised = {1, 0};
  o.sparsity = 0.04;
  // The ridge is ridge x the images' mean diagonal over the two columns: A / 2.
  const double expected = (b - 0.2 * std::sqrt(A * E)) / (A * (1 + o.ridge / 2));
  ASSERT_GT(expected, 0);
  std::vector<uint8_t> active{1, 1};
  auto x = solve_linear(T, pts, o, active);
  EXPECT_NEAR(x[0].x, expected, 1e-6 * expected);
  EXPECT_NEAR(x[1].x, 40.0, 1e-3);
  size_t off = 9;
  auto relaxed = solve_linear_relaxed(T, pts, o, active, &off);
  EXPECT_EQ(off, 0u) << "the readings must not switch the images' piece off";
  EXPECT_NEAR(relaxed[0].x, b / (A * (1 + o.ridge / 2)), 1e-6 * b / A);
}

// Two triangles of one light, the surfaces' image rows of both 30 % too bright (the tint the
// priors' albedo gives them), the first read by a bracket at the truth: the object smoothing at
// the readings' scale makes the unread triangle follow the read one (v17), where at the image
// rows' scale it kept the images' error (x 1.29).
TEST(LightingSolve, AReadLightsUnreadTrianglesFollowItsReadings) {
  TransportMatrix T;
  T.emitters = 2;
  T.emitter_object = {5, 5};
  std::vector<ShadingPoint> pts;
  auto add_row = [&](uint32_t column, float observed, float reading_weight) {
    ShadingPoint sp;
    sp.observed = Vec3f(observed);
    sp.reading_weight = reading_weight;
    pts.push_back(sp);
    T.col.push_back(column);
    T.val.push_back(Vec3f(1));
    T.row_ptr.push_back(T.col.size());
    T.indirect.push_back(Vec3f(0));
    T.sees_emitter.push_back(reading_weight > 0);
  };
  for (uint32_t c = 0; c < 2; ++c)
    for (int p = 0; p < 50; ++p) add_row(c, 2.6f, 0);
  for (int p = 0; p < 20; ++p) add_row(0, 2.0f, 4096);
  LightingOptions o;
  o.ldr = false;
  o.group_smoothing = 0.1;
  std::vector<uint8_t> active{1, 1};
  const auto x = solve_linear(T, pts, o, active);
  EXPECT_NEAR(x[0].x, 2.0, 0.01);
  EXPECT_NEAR(x[1].x, 2.0, 0.05) << "the unread triangle follows the readings";
  // Unread, the same light keeps the images' level: the smoothing charges only the spread.
  T.emitter_object = {5, 6};
  const auto apart = solve_linear(T, pts, o, active);
  EXPECT_NEAR(apart[1].x, 2.6, 0.01);
}

// Noisy LDR observations of which about half are clamped: leaving the clamped pixels out keeps
// only those whose noise happened to be negative and biases the emission low; the linear
// solve's active set over the clamped pixels (they bind while the prediction is below the clamp)
// must recover it and reach the clamped loss of the truth.
TEST(LightingSolve, LinearHandlesClampedPixelsWithoutBias) {
  Mesh mesh = test_meshes::make_room(4);
  RayScene rays(mesh);
  auto tris = light_triangles(mesh);
  EmitterGeometry em(mesh, tris);
  std::vector<Vec3f> truth(tris.size(), Vec3f(3, 2.5f, 2));
  std::vector<Vec3f> slf_pts{{0, 1.5f, 0}}, slf_val{{0.05f, 0.05f, 0.05f}};
  auto slf = SurfaceLightField::from_points(slf_pts, slf_val, 4, Vec3f(-4), 8);
  auto pts = floor_points(rays, BrdfParams{Vec3f(0.5f), 0.8f, 0.0f}, 400);
  TransportMatrix T = build_transport(rays, em, *slf, pts, 64, 3);
  LightingOptions o;
  o.ldr = true;
  std::vector<float> lum;
  for (size_t p = 0; p < pts.size(); ++p) lum.push_back(T.radiance(p, truth)[1]);
  std::nth_element(lum.begin(), lum.begin() + lum.size() / 2, lum.end());
  const float exposure = 0.8f / lum[lum.size() / 2];  // the median pixel lands at the clamp (0.9^2.2 = 0.79)
  Pcg32 rng(11);
  size_t clamped = 0;
  for (size_t p = 0; p < pts.size(); ++p) {
    Vec3f L = T.radiance(p, truth);
    pts[p].exposure = exposure;
    for (int c = 0; c < 3; ++c) {
      float noisy = exposure * L[c] * (1.0f + 0.3f * (2 * rng.uniform() - 1));
      pts[p].observed[c] = std::round(255.0f * o.crf.apply(c, std::clamp(noisy, 0.0f, 1.0f))) / 255.0f;
    }
    clamped += pts[p].observed[1] >= o.clamp;
  }
  ASSERT_GT(clamped, pts.size() / 4);
  std::vector<uint8_t> active(tris.size(), 1);
  auto lin = solve_linear(T, pts, o, active);
  Vec3f sum_lin(0), sum_true(0);
  for (size_t e = 0; e < tris.size(); ++e) {
    sum_lin += lin[e];
    sum_true += truth[e];
  }
  // The clamped loss of noisy data has its minimum a little below the truth (Adam on it lands at
  // 0.92-0.97 here); leaving the clamped pixels out gave 0.85 and a loss above the truth's.
  for (int c = 0; c < 3; ++c) EXPECT_GT(sum_lin[c] / sum_true[c], 0.865f) << "channel " << c;
  EXPECT_LT(lighting_loss(T, pts, lin, o), lighting_loss(T, pts, truth, o));
}

// Group smoothing charges only the spread inside a group: noise-free data of a uniform light is
// still recovered exactly, and on noisy data the triangles of the panel come out closer to each
// other (and their mean stays the data's) than when solved independently.
TEST(LightingSolve, GroupSmoothingShrinksTheSpreadNotTheMean) {
  Mesh mesh = test_meshes::make_room(4);
  RayScene rays(mesh);
  auto tris = light_triangles(mesh);
  ASSERT_GE(tris.size(), 2u);
  EmitterGeometry em(mesh, tris);
  std::vector<Vec3f> truth(tris.size(), Vec3f(3, 2.5f, 2));
  auto slf = SurfaceLightField::from_points({{0, 1.5f, 0}}, {Vec3f(0.05f)}, 4, Vec3f(-4), 8);
  auto pts = floor_points(rays, BrdfParams{Vec3f(0.5f), 0.8f, 0.0f}, 60);
  TransportMatrix T = build_transport(rays, em, *slf, pts, 64, 3);
  LightingOptions o;
  o.ldr = false;  // radiance data: the solve is one weighted least-squares problem
  std::vector<uint8_t> active(tris.size(), 1);
  auto spread_and_mean = [&](const std::vector<Vec3f>& le) {
    double mean = 0, spread = 0;
    for (const Vec3f& l : le) mean += l.y / double(le.size());
    for (const Vec3f& l : le) spread = std::max(spread, std::abs(l.y - mean));
    return std::pair<double, double>(spread, mean);
  };
  for (size_t p = 0; p < pts.size(); ++p) pts[p].observed = T.radiance(p, truth);
  o.group_smoothing = 10;
  auto exact = solve_linear(T, pts, o, active);
  for (size_t e = 0; e < tris.size(); ++e)
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(exact[e][c], truth[e][c], 1e-3f * truth[e][c]);

  Pcg32 rng(5);
  for (size_t p = 0; p < pts.size(); ++p)
    for (int c = 0; c < 3; ++c) pts[p].observed[c] *= 1.0f + 0.4f * (2 * rng.uniform() - 1);
  o.group_smoothing = 0;
  auto [spread_free, mean_free] = spread_and_mean(solve_linear(T, pts, o, active));
  o.group_smoothing = 10;
  auto [spread_tied, mean_tied] = spread_and_mean(solve_linear(T, pts, o, active));
  EXPECT_LT(spread_tied, 0.2 * spread_free);
  EXPECT_GT(spread_free, 0.01);  // the noise does split the panel when the triangles are free
  EXPECT_NEAR(mean_tied, 2.5, 0.1 * 2.5);
  EXPECT_NEAR(mean_tied, mean_free, 0.05 * mean_free);
}

// The sparsity prior against its closed form. One penalised column t, HDR data y: the penalised
// minimiser of sum (y - t x)^2 / 2 + kappa sqrt(A E) x is x = max(0, (b - kappa sqrt(A E)) / A),
// A = t.t, b = t.y, E = y.y; the relaxed solve then returns the plain least-squares b / A when x >
// 0 and switches the column off when x = 0 (here: when the column explains less than kappa^2 of E).
TEST(LightingSolve, SparsityPriorMatchesItsClosedFormAndRelaxes) {
  TransportMatrix T;
  T.emitters = 1;
  std::vector<ShadingPoint> pts;
  const auto [A, b, E] = add_closed_form_rows(T, pts);
  LightingOptions o;
  o.ldr = false;
  o.penalised = {1};
  o.sparsity = 0.04;
  const double expected = (b - 0.2 * std::sqrt(A * E)) / (A * (1 + o.ridge));
  ASSERT_GT(expected, 0);
  std::vector<uint8_t> active{1};
  auto x = solve_linear(T, pts, o, active);
  EXPECT_NEAR(x[0].x, expected, 1e-4 * expected);
  size_t off = 9;
  auto relaxed = solve_linear_relaxed(T, pts, o, active, &off);
  EXPECT_EQ(off, 0u);
  EXPECT_EQ(active[0], 1);
  EXPECT_NEAR(relaxed[0].x, b / (A * (1 + o.ridge)), 1e-4 * b / A);
  // kappa^2 above the fraction of E the column explains (b^2 / (A E)): it stays off.
  o.sparsity = 1.01 * b * b / (A * E);
  auto none = solve_linear_relaxed(T, pts, o, active, &off);
  EXPECT_EQ(none[0].x, 0.0f);
  EXPECT_EQ(off, 1u);
  EXPECT_EQ(active[0], 0);
}
