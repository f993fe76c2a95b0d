// The NGP problem from a scene's inputs: which pixels train (a hand-made case with every reason to
// skip one), the scene cube from their hits, the two samplers, and the input checks.
#include "learn/ngp_problem.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/rng.h"
#include "render/test_meshes.h"

namespace iif {
namespace {

GSample hit(Vec3f position, int32_t object) {
  GSample s;
  s.position = position;
  s.prim = 0;
  s.object = object;
  return s;
}
GSample miss() { return GSample{}; }

// Two views without a mesh (centre rays only): view 0 is 3x2 with 2 samples per pixel (only the
// first is the pixel centre), view 1 is 1x1. Segments 0 and 1 belong to objects 7 and 8.
struct TinyCase {
  Scene scene;
  GBuffers gbufs;
  Candidates cands;
  Segments segs;

  TinyCase() {
    const float inf = std::numeric_limits<float>::infinity();
    for (const auto& [w, h] : {std::pair{3, 2}, {1, 1}}) {
      View view;
      view.camera.width = w;
      view.camera.height = h;
      scene.views.push_back(view);
    }
    GBuffer g0;
    g0.width = 3, g0.height = 2, g0.spp = 2;
    // Per pixel: the centre sample, then a second sample that must not be looked at.
    g0.samples = {hit({1, 2, 3}, 7),       miss(),           // p0: trains
                  miss(),                  hit({9, 9, 9}, 7),  // p1: centre missed
                  hit({50, 0, 0}, 7),      miss(),           // p2: background (segment -1)
                  hit({100, 100, 100}, 8), miss(),           // p3: segment index out of range
                  hit({inf, 0, 0}, 8),     miss(),           // p4: non-finite hit
                  hit({-1, 0.5f, 4}, 8),   miss()};          // p5: trains
    GBuffer g1;
    g1.width = g1.height = 1;
    g1.samples = {hit({0, 0, 5}, 8)};
    gbufs.views = {g0, g1};
    segs.segments = {{0, 7, 1}, {0, 8, 2}};
    segs.pixel_segment = {{0, 0, -1, 2, 1, 1}, {1}};
    cands.K = 2;
    for (const auto& [w, h] : {std::pair{3, 2}, {1, 1}}) {
      Candidates::PerView pv;
      pv.width = w, pv.height = h;
      pv.data.assign(size_t(cands.K) * w * h * kCandidateChannels, 128);
      cands.views.push_back(pv);
    }
  }
};

TEST(NgpProblem, SelectsValidPixelsInsideASegment) {
  TinyCase c;
  const NgpSceneProblem made = make_ngp_problem(c.scene, c.gbufs, c.cands, c.segs, {false, true});
  const NgpProblem& p = made.problem;
  EXPECT_EQ(made.rays, nullptr);
  EXPECT_EQ(p.K, 2);
  ASSERT_EQ(p.pixels.size(), 3u);
  EXPECT_EQ(p.pixels[0].view, 0u);
  EXPECT_EQ(p.pixels[0].pixel, 0u);
  EXPECT_EQ(p.pixels[1].view, 0u);
  EXPECT_EQ(p.pixels[1].pixel, 5u);
  EXPECT_EQ(p.pixels[2].view, 1u);
  EXPECT_EQ(p.pixels[2].pixel, 0u);
  ASSERT_EQ(p.views.size(), 2u);
  for (size_t v = 0; v < 2; ++v) {
    EXPECT_EQ(p.views[v].width, c.scene.views[v].camera.width);
    EXPECT_EQ(p.views[v].height, c.scene.views[v].camera.height);
    EXPECT_EQ(p.views[v].segment, c.segs.pixel_segment[v].data());
    EXPECT_EQ(p.views[v].candidates, c.cands.views[v].data.data());
  }
  EXPECT_EQ(p.segment_object, (std::vector<int32_t>{7, 8}));
  // The cube spans the training pixels' coordinates only (-1 .. 5), not the skipped hits'.
  const SceneCube want = SceneCube::from_bounds(-1.0f, 5.0f);
  EXPECT_EQ(p.cube.lo, want.lo);
  EXPECT_EQ(p.cube.hi, want.hi);
}

// A view without candidates (an exposure bracket, fusion.import_candidates) and without a
// segment map gives no training pixel; with a segment map it is an error saying what to connect.
TEST(NgpProblem, AViewWithoutCandidatesGivesNoPixels) {
  TinyCase c;
  c.cands.views[1] = Candidates::PerView{};
  c.segs.pixel_segment[1].clear();
  const NgpSceneProblem made = make_ngp_problem(c.scene, c.gbufs, c.cands, c.segs, {false, true});
  const NgpProblem& p = made.problem;
  ASSERT_EQ(p.pixels.size(), 2u);
  for (const auto& px : p.pixels) EXPECT_EQ(px.view, 0u);
  ASSERT_EQ(p.views.size(), 2u);
  EXPECT_EQ(p.views[1].width, 1);
  EXPECT_EQ(p.views[1].segment, nullptr);
  EXPECT_EQ(p.views[1].candidates, nullptr);
  const SceneCube want = SceneCube::from_bounds(-1.0f, 4.0f);  // view 1's hit (z = 5) is not a training pixel
  EXPECT_EQ(p.cube.lo, want.lo);
  EXPECT_EQ(p.cube.hi, want.hi);

  c.segs.pixel_segment[1] = {1};
  try {
    make_ngp_problem(c.scene, c.gbufs, c.cands, c.segs, {false, true});
    ADD_FAILURE() << "segments of a view without candidates were accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("view 1 has no candidates"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("connect the candidates"), std::string::npos) << e.what();
  }
}

TEST(NgpProblem, WithoutTheObjectCheckNoSegmentHasAnObject) {
  TinyCase c;
  const NgpSceneProblem made = make_ngp_problem(c.scene, c.gbufs, c.cands, c.segs, {false, false});
  EXPECT_EQ(made.problem.segment_object, (std::vector<int32_t>{-1, -1}));
  EXPECT_EQ(made.problem.pixels.size(), 3u);
}

TEST(NgpProblem, NoTrainingPixelGivesTheUnitCube) {
  TinyCase c;
  for (auto& ps : c.segs.pixel_segment) std::fill(ps.begin(), ps.end(), -1);
  const NgpSceneProblem made = make_ngp_problem(c.scene, c.gbufs, c.cands, c.segs, {false, true});
  EXPECT_TRUE(made.problem.pixels.empty());
  EXPECT_EQ(made.problem.cube.lo, 0.0f);
  EXPECT_EQ(made.problem.cube.hi, 1.0f);
}

TEST(NgpProblem, CentreSamplerReturnsTheGBufferCentreHits) {
  TinyCase c;
  const NgpSceneProblem made = make_ngp_problem(c.scene, c.gbufs, c.cands, c.segs, {false, true});
  // The sub-pixel position is ignored; pixel 1's second (valid) sample is not the centre.
  const std::vector<RayRequest> req = {{0, 0, 0.9f, 0.1f}, {0, 1, 1.5f, 0.5f}, {0, 5, 2.5f, 1.5f}, {1, 0, 0.5f, 0.5f}};
  std::vector<RayHit> out(req.size());
  made.problem.sampler(req.data(), req.size(), out.data());
  for (size_t i = 0; i < req.size(); ++i) {
    const GBuffer& g = c.gbufs.views[req[i].view];
    const GSample& s = g.samples[size_t(req[i].pixel) * g.spp];
    EXPECT_EQ(out[i].valid, s.valid()) << i;
    EXPECT_EQ(out[i].object, s.object) << i;
    if (s.valid()) {
      EXPECT_EQ(out[i].position, s.position) << i;
    }
  }
  EXPECT_FALSE(out[1].valid);
}

TEST(NgpProblem, RejectsInputsThatDisagree) {
  const auto message = [](const TinyCase& c) {
    try {
      make_ngp_problem(c.scene, c.gbufs, c.cands, c.segs, {false, true});
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  {
    TinyCase c;
    c.gbufs.views.pop_back();
    EXPECT_EQ(message(c), "inputs disagree on the number of views: scene 2, gbuffers 1, candidates 2, segments 2");
  }
  {
    TinyCase c;
    c.cands.views[1].data.pop_back();
    EXPECT_EQ(message(c), "view 1: gbuffer / candidates / segments resolution differs from the camera's 1x1");
  }
  {
    TinyCase c;
    c.segs.pixel_segment[0].push_back(0);
    EXPECT_EQ(message(c), "ngp problem: view 0: candidates are 3x2, the segment map has 7 pixels");
  }
  {
    TinyCase c;  // no mesh to cast jittered rays through
    EXPECT_THROW(make_ngp_problem(c.scene, c.gbufs, c.cands, c.segs, {true, true}), std::invalid_argument);
  }
}

// Two quads at z = 2 in front of a camera at the origin (90° field of view, 8x4 pixels): object 3
// fills pixel columns 2-3, object 5 columns 4-5; columns 0-1 and 6-7 see nothing.
struct QuadsCase {
  Scene scene;
  GBuffers gbufs;
  Candidates cands;
  Segments segs;

  QuadsCase() {
    test_meshes::add_quad(scene.mesh, {-1, -1, 2}, {1, 0, 0}, {0, 2, 0}, 3);
    test_meshes::add_quad(scene.mesh, {0, -1, 2}, {1, 0, 0}, {0, 2, 0}, 5);
    View view;
    view.camera = test_meshes::look_at({0, 0, 0}, {0, 0, 1}, {0, -1, 0}, 8, 4, 0.5f * float(M_PI));
    scene.views.push_back(view);
    RayScene rays(scene.mesh);
    gbufs.views.push_back(render_gbuffer(rays, view.camera, 1, false, 0));
    segs.segments = {{0, 3, 0}, {0, 5, 0}};
    std::vector<int32_t> ps(32, -1);
    for (int p = 0; p < 32; ++p) {
      const GSample& s = gbufs.views[0].samples[p];
      if (s.valid()) ps[p] = s.object == 3 ? 0 : 1;
    }
    segs.pixel_segment.push_back(ps);
    cands.K = 1;
    Candidates::PerView pv;
    pv.width = 8, pv.height = 4;
    pv.data.assign(32 * kCandidateChannels, 0);
    cands.views.push_back(pv);
  }
};

TEST(NgpProblem, JitteredRaysHitThePixelsObject) {
  QuadsCase c;
  const NgpSceneProblem made = make_ngp_problem(c.scene, c.gbufs, c.cands, c.segs, {true, true});
  const NgpProblem& p = made.problem;
  ASSERT_NE(made.rays, nullptr);
  ASSERT_EQ(p.pixels.size(), 16u);  // columns 2-5, 4 rows
  for (const auto& px : p.pixels) {
    const int x = int(px.pixel % 8);
    EXPECT_TRUE(x >= 2 && x <= 5) << px.pixel;
  }
  EXPECT_EQ(p.segment_object, (std::vector<int32_t>{3, 5}));
  // More requests than one chunk of the parallel intersect, at sub-pixel positions away from the
  // quads' edges (integer u), over every pixel of the view (misses included).
  Pcg32 rng(11, 2);
  std::vector<RayRequest> req(2500);
  for (size_t i = 0; i < req.size(); ++i) {
    const uint32_t pixel = uint32_t(i % 32);
    req[i] = {0, pixel, float(pixel % 8) + 0.05f + 0.9f * rng.uniform(), float(pixel / 8) + 0.05f + 0.9f * rng.uniform()};
  }
  std::vector<RayHit> out(req.size());
  p.sampler(req.data(), req.size(), out.data());
  for (size_t i = 0; i < req.size(); ++i) {
    const int32_t s = c.segs.pixel_segment[0][req[i].pixel];
    if (s < 0) {
      EXPECT_FALSE(out[i].valid) << i;
      continue;
    }
    ASSERT_TRUE(out[i].valid) << i;
    EXPECT_EQ(out[i].object, p.segment_object[s]) << i;
    // The hit lies on the plane z = 2 where the ray through (u, v) meets it: x = (u - 4) / 2.
    EXPECT_NEAR(out[i].position.z, 2.0f, 1e-4f) << i;
    EXPECT_NEAR(out[i].position.x, (req[i].u - 4.0f) / 2.0f, 1e-4f) << i;
    EXPECT_NEAR(out[i].position.y, (req[i].v - 2.0f) / 2.0f, 1e-4f) << i;
  }
}

TEST(NgpProblem, CentreRequestsOfTheJitteredSamplerMatchTheGBuffer) {
  QuadsCase c;
  RayScene rays(c.scene.mesh);
  const RaySampler jittered = jittered_ray_sampler(c.scene, rays);
  const RaySampler centre = gbuffer_ray_sampler(c.gbufs);
  std::vector<RayRequest> req;
  for (uint32_t p = 0; p < 32; ++p) req.push_back({0, p, float(p % 8) + 0.5f, float(p / 8) + 0.5f});
  std::vector<RayHit> a(req.size()), b(req.size());
  jittered(req.data(), req.size(), a.data());
  centre(req.data(), req.size(), b.data());
  for (size_t i = 0; i < req.size(); ++i) {
    ASSERT_EQ(a[i].valid, b[i].valid) << i;
    if (!a[i].valid) continue;
    EXPECT_EQ(a[i].object, b[i].object) << i;
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(a[i].position[k], b[i].position[k], 1e-5f) << i;
  }
}

}  // namespace
}  // namespace iif
