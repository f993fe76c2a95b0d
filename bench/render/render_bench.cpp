// Ray throughput of the path tracer against raw Embree rtcIntersect1 on the same scene.
//
//   build-render/bench/render_bench [--width W] [--height H] [--spp N] [--depth D] [--threads T]
//
// Scene: a closed room (6 x 3 x 8) with a ceiling light panel and furniture-like boxes, about
// 200 triangles (the geometry of the synthetic presets). "Raw" traces rays recorded from the
// same camera paths (primary rays plus cosine-distributed bounces from their hits) with
// RayScene::intersect (one rtcIntersect1 each) in a TBB loop; "path tracer" renders the view at
// the given depth and counts every ray it traces (closest-hit and shadow). The ratio says what
// shading, sampling and bookkeeping cost on top of tracing (aim: >= 0.5).
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "core/rng.h"
#include "render/brdf.h"
#include "render/path_tracer.h"
#include "render/ray_scene.h"
#include "render/test_meshes.h"

using namespace iif;

namespace {

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Per-object materials: diffuse walls, a glossy dielectric, metals, so that both lobes run.
struct RoomMaterials final : MaterialSource {
  BrdfParams at(const Vec3f&, uint32_t, int32_t object) const override {
    switch (object % 4) {
      case 0: return BrdfParams{Vec3f(0.7f, 0.65f, 0.6f), 0.9f, 0.0f};
      case 1: return BrdfParams{Vec3f(0.8f), 0.5f, 0.0f};
      case 2: return BrdfParams{Vec3f(0.9f, 0.6f, 0.3f), 0.25f, 1.0f};
      default: return BrdfParams{Vec3f(0.2f, 0.3f, 0.6f), 0.1f, 0.0f};
    }
  }
};

// Rays as a path tracer would trace them: primary rays and a few cosine-distributed bounces.
std::vector<Ray> record_rays(const RayScene& rs, const Camera& cam, int spp, int depth) {
  std::vector<Ray> rays;
  rays.reserve(size_t(cam.width) * cam.height * spp * depth);
  Pcg32 rng(1, 2);
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x)
      for (int s = 0; s < spp; ++s) {
        Ray r = cam.ray(x + rng.uniform(), y + rng.uniform());
        for (int d = 0; d < depth; ++d) {
          rays.push_back(r);
          Hit h = rs.intersect(r);
          if (!h.valid) break;
          Vec3f n = dot(h.ng, r.dir) > 0 ? -h.ng : h.ng;
          Vec3f wi = Frame(n).to_world(sample_cosine_hemisphere(rng.uniform(), rng.uniform()));
          r = Ray{rs.hit_position(h) + n * rs.scene_epsilon(), normalize(wi)};
        }
      }
  return rays;
}

struct Row {
  std::string what;
  double rays = 0, seconds = 0;
  double rate() const { return rays / seconds; }
};

}  // namespace

int main(int argc, char** argv) {
  int W = 320, H = 240, spp = 8, depth = 5, threads = 0;
  for (int i = 1; i + 1 < argc; i += 2) {
    std::string a = argv[i];
    int v = std::atoi(argv[i + 1]);
    if (a == "--width") W = v;
    else if (a == "--height") H = v;
    else if (a == "--spp") spp = v;
    else if (a == "--depth") depth = v;
    else if (a == "--threads") threads = v;
    else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    }
  }
  int nthreads = threads > 0 ? threads : tbb::this_task_arena::max_concurrency();
  tbb::task_arena arena(nthreads);

  Mesh mesh = test_meshes::make_room(16);
  RayScene rs(mesh);
  Emitters em;
  em.triangles = {12, 13};  // the ceiling panel (object 1)
  em.radiance = {Vec3f(15.0f), Vec3f(15.0f)};
  RoomMaterials mats;
  PathTracer pt(rs, mats, em);
  // From a top corner of the room, looking across it and down at the furniture.
  Camera cam = test_meshes::look_at({-2.8f, -1.1f, -3.8f}, {0.8f, 0.9f, 1.5f}, {0, -1, 0}, W, H, 1.4f);

  std::vector<Ray> rays = record_rays(rs, cam, std::max(1, spp / 4), depth);
  std::vector<Row> rows;

  // Raw closest-hit throughput: one rtcIntersect1 per ray.
  {
    std::vector<uint32_t> sink(rays.size());
    double best = 1e30;
    for (int rep = 0; rep < 3; ++rep) {
      double t0 = now();
      arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<size_t>(0, rays.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
          FtzDazScope ftz;
          for (size_t i = r.begin(); i < r.end(); ++i) sink[i] = rs.intersect(rays[i]).prim;
        });
      });
      best = std::min(best, now() - t0);
    }
    rows.push_back({"raw rtcIntersect1", double(rays.size()), best});
  }
  // The same rays through rtcIntersect16 packets (incoherent after the first bounce).
  {
    std::vector<Hit> hits(rays.size());
    double best = 1e30;
    for (int rep = 0; rep < 3; ++rep) {
      double t0 = now();
      arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<size_t>(0, rays.size() / 16, 256), [&](const tbb::blocked_range<size_t>& r) {
          FtzDazScope ftz;
          rs.intersect_many(&rays[r.begin() * 16], &hits[r.begin() * 16], (r.end() - r.begin()) * 16);
        });
      });
      best = std::min(best, now() - t0);
    }
    rows.push_back({"raw rtcIntersect16 packets", double(rays.size() / 16 * 16), best});
  }
  // The path tracer: every ray it traces, closest-hit and shadow.
  PathTracerOptions opt;
  opt.spp = spp;
  opt.max_depth = depth;
  opt.rr_depth = depth + 1;  // no roulette: every path runs to full depth unless it escapes
  double best = 1e30;
  RenderStats stats;
  for (int rep = 0; rep < 2; ++rep) {
    RenderStats s;
    double t0 = now();
    arena.execute([&] { pt.render(cam, opt, 0, &s); });
    double t = now() - t0;
    if (t < best) {
      best = t;
      stats = s;
    }
  }
  rows.push_back({"path tracer (all rays)", double(stats.total()), best});

  std::printf("scene: room, %zu triangles; image %dx%d, spp %d, depth %d, threads %d\n", mesh.triangles.size(), W, H,
              spp, depth, nthreads);
  std::printf("%-30s %12s %10s %12s\n", "measure", "rays", "seconds", "Mrays/s");
  for (const auto& r : rows) std::printf("%-30s %12.0f %10.3f %12.2f\n", r.what.c_str(), r.rays, r.seconds, r.rate() / 1e6);
  std::printf("path tracer: %.0f closest + %.0f shadow rays, %.3f Msamples/s\n", double(stats.closest_rays),
              double(stats.shadow_rays), double(W) * H * spp / best / 1e6);
  std::printf("ratio path tracer / raw rtcIntersect1: %.2f\n", rows[2].rate() / rows[0].rate());
  return 0;
}
