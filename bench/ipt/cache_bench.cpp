// Transport cache throughput vs raw Embree.
//
// Scene: the render tests' procedural room (12 boxes + light panel). Points: pixel-centre hits
// of a 160x120 camera. The cache integrates D + 6 specular levels per point (the published
// 256 + 64 + 5 x 128 = 960 rays) with a 256^3 SLF and the emitters; "raw" casts the same number
// of cosine-distributed rays from the same points with rtcIntersect1 and does nothing else.
// Both run on all threads with TBB. Prints rays/s and the ratio (target: within 2x).
//
// Usage: ipt_cache_bench [points=4096] [repeats=3]
#include <embree3/rtcore.h>
#include <tbb/parallel_for.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>

#include "core/rng.h"
#include "ipt/emitter_geometry.h"
#include "ipt/surface_light_field.h"
#include "ipt/transport_cache.h"
#include "render/brdf.h"
#include "render/ray_scene.h"
#include "render/test_meshes.h"

using namespace iif;
using namespace iif::ipt;
using Clock = std::chrono::steady_clock;

int main(int argc, char** argv) {
  const int n_points = argc > 1 ? std::atoi(argv[1]) : 4096;
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 3;
  Mesh mesh = test_meshes::make_room(12);
  RayScene rays(mesh);
  Camera cam = test_meshes::look_at({0.5f, -0.8f, -3.5f}, {0, 0.8f, 1}, {0, -1, 0}, 160, 120, 1.2f);

  std::vector<CachePoint> pts;
  std::vector<Vec3f> slf_p, slf_r;
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      Ray r = cam.ray(x + 0.5f, y + 0.5f);
      Hit h = rays.intersect(r);
      if (!h.valid) continue;
      CachePoint p;
      p.position = r.origin + r.dir * h.t;
      p.normal = dot(h.ng, r.dir) < 0 ? h.ng : -h.ng;
      p.wo = -r.dir;
      p.prim = int32_t(h.prim);
      slf_p.push_back(p.position);
      slf_r.push_back(Vec3f(0.2f + 0.1f * float(mesh.object_id[h.prim] % 3)));
      pts.push_back(p);
    }
  // SLF over the whole room: also fill it from random rays so most secondary hits find a voxel.
  Pcg32 rng(1, 2);
  for (int i = 0; i < 400000; ++i) {
    Vec3f o{rng.uniform() * 5 - 2.5f, rng.uniform() * 2 - 1, rng.uniform() * 7 - 3.5f};
    Vec3f d = normalize(Vec3f(rng.normal(), rng.normal(), rng.normal()));
    Hit h = rays.intersect(Ray{o, d});
    if (h.valid) {
      slf_p.push_back(o + d * h.t);
      slf_r.push_back(Vec3f(0.3f));
    }
  }
  Vec3f lo = rays.bounds_min(), hi = rays.bounds_max();
  float size = max_component(hi - lo) * 1.02f;
  auto slf = SurfaceLightField::from_points(slf_p, slf_r, 256, lo - Vec3f(0.01f * size), size);
  std::vector<uint32_t> tris;
  for (uint32_t t = 0; t < mesh.triangles.size(); ++t)
    if (mesh.object_id[t] == 1) tris.push_back(t);
  EmitterGeometry em(mesh, tris);
  std::vector<Vec3f> le(tris.size(), Vec3f(10));
  IncidentLight li(rays, em, le, *slf);
  std::vector<CachePoint> sub;
  for (int i = 0; i < n_points; ++i) sub.push_back(pts[(size_t(i) * 7919) % pts.size()]);

  CacheOptions o;
  std::vector<float> out;
  double best_cache = 0;
  uint64_t nrays = 0;
  for (int r = 0; r < repeats; ++r) {
    auto t0 = Clock::now();
    nrays = integrate_cache(li, em, le, sub, o, rays.scene_epsilon(), out);
    double s = std::chrono::duration<double>(Clock::now() - t0).count();
    best_cache = std::max(best_cache, double(nrays) / s);
  }

  // Raw Embree on the same mesh, same origins, cosine directions, same ray count.
  RTCDevice dev = rtcNewDevice(nullptr);
  RTCScene sc = rtcNewScene(dev);
  RTCGeometry geom = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                         3 * sizeof(float), mesh.positions.size()));
  for (size_t i = 0; i < mesh.positions.size(); ++i)
    for (int c = 0; c < 3; ++c) vb[3 * i + c] = mesh.positions[i][c];
  auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                            3 * sizeof(unsigned), mesh.triangles.size()));
  for (size_t i = 0; i < mesh.triangles.size(); ++i)
    for (int c = 0; c < 3; ++c) ib[3 * i + c] = mesh.triangles[i][c];
  rtcCommitGeometry(geom);
  rtcAttachGeometry(sc, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(sc);
  const size_t per_point = nrays / sub.size();
  const float eps = rays.scene_epsilon();
  double best_raw = 0;
  std::vector<uint32_t> hits_per_point(sub.size());
  for (int r = 0; r < repeats; ++r) {
    auto t0 = Clock::now();
    tbb::parallel_for(tbb::blocked_range<size_t>(0, sub.size(), 64), [&](const tbb::blocked_range<size_t>& br) {
      enable_ftz_daz();
      RTCIntersectContext ctx;
      rtcInitIntersectContext(&ctx);
      for (size_t p = br.begin(); p < br.end(); ++p) {
        Pcg32 g(3, p);
        Frame f(sub[p].normal);
        Vec3f org = sub[p].position + sub[p].normal * eps;
        uint32_t hits = 0;
        for (size_t k = 0; k < per_point; ++k) {
          Vec3f d = f.to_world(sample_cosine_hemisphere(g.uniform(), g.uniform()));
          RTCRayHit rh;
          rh.ray.org_x = org.x, rh.ray.org_y = org.y, rh.ray.org_z = org.z;
          rh.ray.dir_x = d.x, rh.ray.dir_y = d.y, rh.ray.dir_z = d.z;
          rh.ray.tnear = 0, rh.ray.tfar = 1e30f, rh.ray.mask = ~0u, rh.ray.flags = 0, rh.ray.time = 0;
          rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
          rtcIntersect1(sc, &ctx, &rh);
          hits += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
        }
        hits_per_point[p] = hits;
      }
    });
    double s = std::chrono::duration<double>(Clock::now() - t0).count();
    best_raw = std::max(best_raw, double(per_point * sub.size()) / s);
  }
  rtcReleaseScene(sc);
  rtcReleaseDevice(dev);
  std::printf("| scene | points | rays/point | cache Mrays/s | raw rtcIntersect1 Mrays/s | raw / cache |\n");
  std::printf("|---|---|---|---|---|---|\n");
  std::printf("| room (%zu tris) | %zu | %zu | %.2f | %.2f | %.2f |\n", mesh.triangles.size(), sub.size(), per_point,
              best_cache / 1e6, best_raw / 1e6, best_raw / best_cache);
  return 0;
}
