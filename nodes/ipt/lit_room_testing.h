// A small scene for the tests of the ipt pipelines (lighting_pipeline_test, transport_cache_build_test,
// parameter_fit_pipeline_test): the closed test room (render/test_meshes.h make_room, y down: the
// ceiling is at y = -1.5) with two boxes on the floor, lit only by its ceiling panel, seen by three
// HDR views (one looks up at the panel, two down at the floor). The images are path-traced with
// direct light only (`depth` 1, the default), so the empty surface light field is the right
// indirect light — for a solve that gives unseen surfaces no light of their own
// (LightingPipelineOptions::model_unseen = false); `depth` 2 adds the first bounce, which that
// option models where the SLF is empty — and through the
// pixel centres, as the G-buffer's rays: a pixel at the panel's edge is the panel's or the
// ceiling's, not a mix (the pipelines model one surface per pixel).
#pragma once
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "ipt/constant_field_testing.h"
#include "ipt/surface_light_field.h"
#include "ipt/values.h"
#include "render/gbuffer.h"
#include "render/path_tracer.h"
#include "render/test_meshes.h"

namespace iif::ipt::test_support {

constexpr int32_t kPanel = 1;  // make_room's light panel under the ceiling
inline const Vec3f kPanelRadiance(3.0f, 2.5f, 2.0f);
inline const MaterialSample kRoomMaterial = constant_sample(Vec3f(0.6f, 0.5f, 0.4f), 0.7f, 0.0f);

struct LitRoom {
  Scene scene;
  GBuffers gbuffers;
  std::shared_ptr<SurfaceLightField> slf = SurfaceLightField::from_points({}, {}, 8, Vec3f(-4), 8);
  std::shared_ptr<ConstantField> materials;  // the true materials, everywhere `material`
  EmitterSet truth;                          // the panel's triangles with kPanelRadiance
  std::vector<uint32_t> panel;
  explicit LitRoom(MaterialSample material = kRoomMaterial, int spp = 64, int depth = 1) {
    materials = std::make_shared<ConstantField>(material);
    scene.mesh = test_meshes::make_room(2);
    scene.ldr = false;
    for (uint32_t t = 0; t < scene.mesh.triangles.size(); ++t)
      if (scene.mesh.object_id[t] == kPanel) panel.push_back(t);
    truth.emitters = Emitters{panel, std::vector<Vec3f>(panel.size(), kPanelRadiance)};
    struct Constant : MaterialSource {
      BrdfParams p;
      BrdfParams at(const Vec3f&, uint32_t, int32_t) const override { return p; }
    } mat;
    mat.p = BrdfParams{material.albedo, material.roughness, material.metallic};
    RayScene rays(scene.mesh);
    PathTracer pt(rays, mat, truth.emitters);
    PathTracerOptions po;
    po.spp = spp;
    po.max_depth = depth;
    const Vec3f up(0, -1, 0);
    const std::pair<Vec3f, Vec3f> eye_target[] = {
        {{0.2f, 1.0f, -3.0f}, {0.0f, -1.5f, 0.0f}},
        {{0.3f, -1.2f, -3.5f}, {0.0f, 1.5f, 0.5f}},
        {{-0.5f, -1.2f, 3.5f}, {0.0f, 1.5f, -0.5f}},
    };
    int v = 0;
    for (const auto& [eye, target] : eye_target) {
      View view;
      view.name = "view" + std::to_string(v);
      view.camera = test_meshes::look_at(eye, target, up, 48, 36, 1.3f);
      view.image = Image(view.camera.width, view.camera.height, 3, 0.0f);
      for (int y = 0; y < view.camera.height; ++y)
        for (int x = 0; x < view.camera.width; ++x) {
          Vec3f L(0);
          const uint64_t stream = (uint64_t(v) * 4096 + uint64_t(y * view.camera.width + x)) * uint64_t(po.spp);
          const Ray ray = view.camera.ray(float(x) + 0.5f, float(y) + 0.5f);
          for (int s = 0; s < po.spp; ++s) L += pt.radiance(ray, po, stream + uint64_t(s));
          for (int c = 0; c < 3; ++c) view.image.at(x, y, c) = L[c] / float(po.spp);
        }
      scene.views.push_back(std::move(view));
      gbuffers.views.push_back(render_gbuffer(rays, scene.views.back().camera, 1, false, 0));
      ++v;
    }
  }
};

// One room per test program, built on first use (path-tracing it takes ~0.1 s).
inline const LitRoom& shared_lit_room() {
  static const LitRoom r;
  return r;
}

// One flag per mesh triangle, 1 on the room's panel (the emitter flags of ipt/brackets.h).
inline std::vector<uint8_t> panel_flags(const LitRoom& room) {
  std::vector<uint8_t> f(room.scene.mesh.triangles.size(), 0);
  for (uint32_t t : room.panel) f[t] = 1;
  return f;
}

// The room's views read as LDR at `exposure`: clamp(exposure L, 0, 1), no response (a Scene is not
// copyable: mesh, views and the LDR flag, what the ipt pipelines read).
inline std::unique_ptr<Scene> ldr_copy(const LitRoom& room, float exposure = 1.0f) {
  auto s = std::make_unique<Scene>();
  s->mesh = room.scene.mesh;
  s->views = room.scene.views;
  s->ldr = true;
  for (auto& v : s->views)
    for (float& x : v.image.data) x = std::clamp(x * exposure, 0.0f, 1.0f);
  return s;
}

// A copy of an (HDR) view taken at exposure e: its exposure e, its image clamp(e L, 0, 1), no response.
inline View exposed_view(const View& view, float e) {
  View v = view;
  v.exposure = e;
  for (float& x : v.image.data) x = std::clamp(x * e, 0.0f, 1.0f);
  return v;
}

// The room as LDR at exposure 1 (every panel pixel clips) with `brackets` more views: view 0
// again, `stops` stops short (exposure 2^-stops: a bracket, ipt/brackets.h, from 3 stops on; at
// 4 the panel reads (0.19, 0.16, 0.13)).
struct BracketedRoom {
  std::unique_ptr<Scene> scene;
  GBuffers gbuffers;
  explicit BracketedRoom(const LitRoom& room, int stops = 4, int brackets = 1)
      : scene(ldr_copy(room, 1.0f)) {
    gbuffers.views = room.gbuffers.views;
    const float e = std::ldexp(1.0f, -stops);
    for (int b = 0; b < brackets; ++b) {
      View bracket = exposed_view(room.scene.views[0], e);
      bracket.name = "view0_bracket" + std::to_string(b);
      scene->views.push_back(std::move(bracket));
      gbuffers.views.push_back(room.gbuffers.views[0]);
    }
  }
};

}  // namespace iif::ipt::test_support
