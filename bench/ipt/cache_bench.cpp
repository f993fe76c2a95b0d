// Transport cache throughput vs raw Embree on the same scene and the same rays.
//
// Scene: the render tests' procedural room (12 boxes + light panel), or a scene folder. Points:
// pixel-centre hits of a 160x120 camera (the scene's first view). The cache integrates D + 6
// specular levels per point (the published 256 + 64 + 5 x 128 samples; GGX samples below the
// horizon trace nothing) with a 256^3 SLF and the emitters. "Raw" traces exactly the cache's
// rays (cache_sample_rays, generated before the clock starts) and does nothing else, through
// each Embree path that fits them: rtcIntersect1 per ray, rtcIntersect16 packets of one point's
// consecutive rays, and the rtcIntersect1M stream of one point's rays, on three builds of the
// scene: Embree's defaults (what the cache's CacheRayScene builds, since v5); high build quality
// without the robust flag (RayScene(mesh, false), the cache's scene before v5); robust + high
// quality (RayScene's default). Plus one row for what v4 traced: rtcIntersect16 with the
// COHERENT context flag (RayScene::intersect_many) on the high-quality build. The baseline of
// the ratio is the fastest raw path (by CPU rate). Every path runs once per round on every
// thread (TBB), rounds repeated, best of `repeats`, so a change of load hits all alike. Both
// wall-clock and process-CPU rates are printed (the CPU rate is steadier on a shared host).
//
// Usage: ipt_cache_bench [points=4096] [repeats=3] [scene folder | room] [breakdown]
// breakdown: also the cache's cost per ray by stage (sampling, Embree packets, emitter/SLF
// look-ups, accumulation), its values against a ray-by-ray reference, where secondary hits land
// in the SLF. SLF_RES=<n> in the environment changes the SLF resolution (table-size experiments).
#include <embree3/rtcore.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <functional>
#include <string>

#include "core/rng.h"
#include "ipt/emitter_geometry.h"
#include "ipt/surface_light_field.h"
#include "ipt/transport_cache.h"
#include "render/brdf.h"
#include "render/ray_scene.h"
#include "render/test_meshes.h"
#include "scene/fipt_loader.h"

using namespace iif;
using namespace iif::ipt;
using Clock = std::chrono::steady_clock;

namespace {

double cpu_seconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

struct Rate {
  double wall = 0, cpu = 0;  // rays per second, best of the repeats
};

Rate measure(int repeats, uint64_t rays, const std::function<void()>& body) {
  Rate r;
  for (int k = 0; k < repeats; ++k) {
    double c0 = cpu_seconds();
    auto t0 = Clock::now();
    body();
    double wall = std::chrono::duration<double>(Clock::now() - t0).count();
    double cpu = cpu_seconds() - c0;
    r.wall = std::max(r.wall, double(rays) / wall);
    r.cpu = std::max(r.cpu, double(rays) / cpu);
  }
  return r;
}

// config 0: Embree's defaults (the cache's CacheRayScene); 1: high build quality
// (RayScene(mesh, false), the cache before v5); 2: robust + high quality (RayScene's default).
RTCScene make_scene(RTCDevice dev, const Mesh& mesh, int config) {
  RTCScene sc = rtcNewScene(dev);
  RTCGeometry geom = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  if (config == 2) rtcSetSceneFlags(sc, RTC_SCENE_FLAG_ROBUST);
  if (config >= 1) {
    rtcSetSceneBuildQuality(sc, RTC_BUILD_QUALITY_HIGH);
    rtcSetGeometryBuildQuality(geom, RTC_BUILD_QUALITY_HIGH);
  }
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
  return sc;
}

void fill(RTCRayHit& rh, const Vec3f& o, const Vec3f& d) {
  rh.ray.org_x = o.x, rh.ray.org_y = o.y, rh.ray.org_z = o.z;
  rh.ray.dir_x = d.x, rh.ray.dir_y = d.y, rh.ray.dir_z = d.z;
  rh.ray.tnear = 0, rh.ray.tfar = 1e30f, rh.ray.mask = ~0u, rh.ray.flags = 0, rh.ray.time = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
}

// One point's rays through one Embree path; returns the hit count (kept so nothing is elided).
uint32_t trace_raw(RTCScene sc, int mode, const Vec3f& org, const Vec3f* dir, size_t n, std::vector<RTCRayHit>& buf) {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  uint32_t hits = 0;
  if (mode == 1) {
    for (size_t k = 0; k < n; ++k) {
      RTCRayHit rh;
      fill(rh, org, dir[k]);
      rtcIntersect1(sc, &ctx, &rh);
      hits += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
    }
  } else if (mode == 16 || mode == 17) {  // 17: with the COHERENT flag, as RayScene::intersect_many
    if (mode == 17) ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    for (size_t base = 0; base < n; base += 16) {
      alignas(64) int valid[16];
      alignas(64) RTCRayHit16 rh;
      for (int i = 0; i < 16; ++i) {
        size_t k = std::min(base + size_t(i), n - 1);
        valid[i] = base + size_t(i) < n ? -1 : 0;
        rh.ray.org_x[i] = org.x, rh.ray.org_y[i] = org.y, rh.ray.org_z[i] = org.z;
        rh.ray.dir_x[i] = dir[k].x, rh.ray.dir_y[i] = dir[k].y, rh.ray.dir_z[i] = dir[k].z;
        rh.ray.tnear[i] = 0, rh.ray.tfar[i] = 1e30f, rh.ray.mask[i] = ~0u, rh.ray.flags[i] = 0, rh.ray.time[i] = 0;
        rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
      }
      rtcIntersect16(valid, sc, &ctx, &rh);
      for (int i = 0; i < 16; ++i) hits += valid[i] && rh.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID;
    }
  } else {  // stream
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
    for (size_t k = 0; k < n; ++k) fill(buf[k], org, dir[k]);
    rtcIntersect1M(sc, &ctx, buf.data(), unsigned(n), sizeof(RTCRayHit));
    for (size_t k = 0; k < n; ++k) hits += buf[k].hit.geomID != RTC_INVALID_GEOMETRY_ID;
  }
  return hits;
}

}  // namespace

int main(int argc, char** argv) {
  const int n_points = argc > 1 ? std::atoi(argv[1]) : 4096;
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 3;
  // Optional third argument: a scene folder (FIPT layout, e.g. the demo scene): its mesh, its first
  // view's camera, emitters = objects named *panel* or *lamp*. Default: the procedural room.
  std::shared_ptr<Scene> loaded;
  if (argc > 3 && std::string(argv[3]) != "room") {
    scene::LoadOptions lo;
    lo.max_views = 1;
    lo.load_truth = false;
    scene::LoadReport rep;
    loaded = scene::load_fipt(argv[3], lo, rep);
  }
  Mesh mesh = loaded ? loaded->mesh : test_meshes::make_room(12);
  RayScene rays(mesh, /*robust=*/false);  // as ipt.transport_cache builds it
  Camera cam = loaded ? loaded->views[0].camera
                      : test_meshes::look_at({0.5f, -0.8f, -3.5f}, {0, 0.8f, 1}, {0, -1, 0}, 160, 120, 1.2f);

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
  const Vec3f blo = rays.bounds_min(), bext = rays.bounds_max() - rays.bounds_min();
  for (int i = 0; i < 400000; ++i) {
    Vec3f o = loaded ? blo + Vec3f(rng.uniform() * bext.x, rng.uniform() * bext.y, rng.uniform() * bext.z)
                     : Vec3f{rng.uniform() * 5 - 2.5f, rng.uniform() * 2 - 1, rng.uniform() * 7 - 3.5f};
    Vec3f d = normalize(Vec3f(rng.normal(), rng.normal(), rng.normal()));
    Hit h = rays.intersect(Ray{o, d});
    if (h.valid) {
      slf_p.push_back(o + d * h.t);
      slf_r.push_back(Vec3f(0.3f));
    }
  }
  Vec3f lo = rays.bounds_min(), hi = rays.bounds_max();
  float size = max_component(hi - lo) * 1.02f;
  auto slf = SurfaceLightField::from_points(slf_p, slf_r, std::getenv("SLF_RES") ? std::atoi(std::getenv("SLF_RES")) : 256, lo - Vec3f(0.01f * size), size);
  std::vector<uint32_t> tris;
  for (uint32_t t = 0; t < mesh.triangles.size(); ++t) {
    const std::string& name = mesh.object_names[size_t(mesh.object_id[t])];
    if (loaded ? name.find("panel") != std::string::npos || name.find("lamp") != std::string::npos : mesh.object_id[t] == 1)
      tris.push_back(t);
  }
  EmitterGeometry em(mesh, tris);
  std::vector<Vec3f> le(tris.size(), Vec3f(10));
  IncidentLight li(rays, em, le, *slf);
  std::vector<CachePoint> sub;
  for (int i = 0; i < n_points; ++i) sub.push_back(pts[(size_t(i) * 7919) % pts.size()]);

  CacheOptions o;
  std::vector<float> out;
  const float eps = rays.scene_epsilon();
  uint64_t nrays = integrate_cache(li, em, le, sub, o, eps, out);  // warm-up

  // The cache's own rays, generated before the clock starts.
  size_t max_rays = size_t(o.diffuse_spp);
  for (int s : o.level_spp) max_rays += size_t(s);
  std::vector<Vec3f> dirs;
  std::vector<size_t> offset{0};
  std::vector<CacheSampleRay> buf(max_rays);
  for (size_t p = 0; p < sub.size(); ++p) {
    size_t n = cache_sample_rays(sub[p], p, o, buf.data());
    for (size_t i = 0; i < n; ++i) dirs.push_back(buf[i].dir);
    offset.push_back(dirs.size());
  }
  if (dirs.size() != nrays) std::fprintf(stderr, "warning: %zu raw rays vs %llu cache rays\n", dirs.size(), (unsigned long long)nrays);

  RTCDevice dev = rtcNewDevice(nullptr);
  RTCScene scenes[3] = {make_scene(dev, mesh, 0), make_scene(dev, mesh, 1), make_scene(dev, mesh, 2)};
  struct Path {
    std::string name;
    std::function<void()> run;
    Rate rate;
  };
  std::vector<Path> paths;
  paths.push_back({"transport cache (integrate_cache)", [&] { integrate_cache(li, em, le, sub, o, eps, out); }, {}});
  std::vector<uint32_t> hits(sub.size());
  const char* config_name[3] = {", default build (the cache's scene)", ", high quality (RayScene(mesh, false))",
                                ", robust + high quality"};
  for (int config = 0; config < 3; ++config)
    for (int mode : {1, 16, 0, 17}) {
      if (mode == 17 && config != 1) continue;
      std::string name = std::string(mode == 17 ? "rtcIntersect16 COHERENT (v4's intersect_many)" : mode == 1 ? "rtcIntersect1" : mode == 16 ? "rtcIntersect16 packets" : "rtcIntersect1M stream") +
                         config_name[config];
      RTCScene sc = scenes[config];
      paths.push_back({"raw " + name, [&, sc, mode] {
        tbb::parallel_for(tbb::blocked_range<size_t>(0, sub.size(), 16), [&](const tbb::blocked_range<size_t>& br) {
          FtzDazScope ftz;
          std::vector<RTCRayHit> stream(max_rays);
          for (size_t p = br.begin(); p < br.end(); ++p)
            hits[p] = trace_raw(sc, mode, sub[p].position + sub[p].normal * eps, &dirs[offset[p]], offset[p + 1] - offset[p], stream);
        });
      }, {}});
    }
  if (argc > 4 && std::string(argv[4]) == "breakdown") {
    // Stages of integrate_cache, each on every thread over the same points: sampling only;
    // + the packets (CacheRayScene::intersect16, what IncidentLight::trace traverses); + the
    // emitter / SLF look-ups (IncidentLight::trace); the whole cache (+ accumulation).
    CacheRayScene fast(mesh);
    auto stage = [&](int upto) {
      tbb::parallel_for(tbb::blocked_range<size_t>(0, sub.size(), 16), [&](const tbb::blocked_range<size_t>& br) {
        FtzDazScope ftz;
        std::vector<CacheSampleRay> smp(max_rays);
        std::vector<Ray> rr(max_rays);
        CacheHits16 hk;
        uint32_t nhit = 0;
        std::vector<Vec3f> L(max_rays);
        for (size_t p = br.begin(); p < br.end(); ++p) {
          size_t n = cache_sample_rays(sub[p], p, o, smp.data());
          const Vec3f org = sub[p].position + sub[p].normal * eps;
          for (size_t i = 0; i < n; ++i) rr[i] = Ray{org, smp[i].dir};
          if (upto == 1)
            for (size_t b = 0; b < n; b += 16) {
              fast.intersect16(&rr[b], std::min<size_t>(16, n - b), hk);
              nhit += uint32_t(hk.prim[0] >= 0);
            }
          if (upto == 2) {
            Pcg32 g(0, p);
            li.trace(rr.data(), n, L.data(), g);
          }
          hits[p] = uint32_t(n) + nhit;
        }
      });
    };
    const char* names[4] = {"sampling + ray set-up", "+ Embree packets (CacheRayScene::intersect16)", "+ SLF lookups (IncidentLight::trace)",
                            "integrate_cache"};
    Rate st[4];
    for (int r = 0; r < repeats; ++r)
      for (int k = 0; k < 4; ++k) {
        Rate x = measure(1, nrays, [&] { if (k < 3) stage(k); else integrate_cache(li, em, le, sub, o, eps, out); });
        st[k].wall = std::max(st[k].wall, x.wall);
        st[k].cpu = std::max(st[k].cpu, x.cpu);
      }
    // Where the SLF-bound hits land (first 256 points): an occupied voxel, a precomputed
    // neighbour-fallback voxel, or nothing (value 0).
    size_t occ = 0, fallback = 0, none = 0, emit = 0, miss = 0;
    for (size_t p = 0; p < std::min<size_t>(256, sub.size()); ++p) {
      const Vec3f org = sub[p].position + sub[p].normal * eps;
      for (size_t i = offset[p]; i < offset[p + 1]; ++i) {
        Hit h = rays.intersect(Ray{org, dirs[i]});
        if (!h.valid) { ++miss; continue; }
        if (em.of_prim(h.prim) >= 0) { ++emit; continue; }
        Vec3f x = org + dirs[i] * h.t;
        if (slf->occupied(x)) ++occ;
        else if (max_component(slf->lookup(x)) > 0) ++fallback;
        else ++none;
      }
    }
    // The cache's values against the same samples traced one ray at a time (rtcIntersect1 on
    // RayScene(mesh, false), the scene the cache traced before v5) and summed in the same order.
    integrate_cache(li, em, le, sub, o, eps, out);
    {
      const int L = int(o.levels.size()), F = cache_floats(L);
      double diff = 0, sum = 0, max_abs = 0;
      size_t same = 0, total = 0;
      for (size_t p = 0; p < std::min<size_t>(512, sub.size()); ++p) {
        const Vec3f org = sub[p].position + sub[p].normal * eps;
        const size_t n = cache_sample_rays(sub[p], p, o, buf.data());
        std::vector<Vec3f> acc(size_t(1 + 2 * L), Vec3f(0));
        for (size_t i = 0; i < n; ++i) {
          Vec3f v = li(org, buf[i].dir);
          if (buf[i].slot == 0) acc[0] += v;
          else acc[size_t(buf[i].slot)] += v * buf[i].w0, acc[size_t(L + buf[i].slot)] += v * buf[i].w1;
        }
        for (int c = 0; c < 3; ++c) {
          float ref[3 + 6 * 16];
          ref[0] = acc[0][c] / float(o.diffuse_spp);
          for (int l = 0; l < L; ++l) {
            ref[1 + l] = acc[size_t(1 + l)][c] / float(o.level_spp[l]);
            ref[1 + L + l] = acc[size_t(1 + L + l)][c] / float(o.level_spp[l]);
          }
          const float* v = &out[p * F];
          float got[3 + 6 * 16];
          got[0] = v[c];
          for (int l = 0; l < L; ++l) got[1 + l] = v[3 + 3 * l + c], got[1 + L + l] = v[3 + 3 * L + 3 * l + c];
          for (int k = 0; k < 1 + 2 * L; ++k) {
            double d = std::abs(double(got[k]) - double(ref[k]));
            diff += d, sum += std::abs(double(ref[k])), max_abs = std::max(max_abs, d);
            same += got[k] == ref[k], ++total;
          }
        }
      }
      std::printf("cache vs ray by ray (512 points): mean rel. diff %.2g, max abs diff %.2g, %.1f%% of values bit-identical\n",
                  diff / sum, max_abs, 100.0 * double(same) / double(total));
    }
    std::printf("secondary hits: %zu occupied voxel, %zu neighbour fallback, %zu empty, %zu emitter, %zu miss\n", occ,
                fallback, none, emit, miss);
    std::printf("| stage | ns per ray (CPU, cumulative) |\n|---|---|\n");
    for (int k = 0; k < 4; ++k) std::printf("| %s | %.1f |\n", names[k], 1e9 / st[k].cpu);
  }
  // Rounds: every path once per round, so a change of the host's load hits all of them alike.
  for (int r = 0; r < repeats; ++r)
    for (Path& p : paths) {
      Rate x = measure(1, nrays, p.run);
      p.rate.wall = std::max(p.rate.wall, x.wall);
      p.rate.cpu = std::max(p.rate.cpu, x.cpu);
    }
  for (RTCScene sc : scenes) rtcReleaseScene(sc);
  rtcReleaseDevice(dev);
  std::printf("| path | Mrays/s (wall) | Mrays/s (CPU) |\n|---|---|---|\n");
  Rate best;
  std::string best_name;
  for (size_t i = 0; i < paths.size(); ++i) {
    std::printf("| %s | %.2f | %.2f |\n", paths[i].name.c_str(), paths[i].rate.wall / 1e6, paths[i].rate.cpu / 1e6);
    if (i > 0 && paths[i].rate.cpu > best.cpu) best = paths[i].rate, best_name = paths[i].name.substr(4);
  }
  const Rate cache = paths[0].rate;
  std::printf("\nSLF: %zu occupied voxels, lookup table %.1f MiB\n", slf->voxels(), double(slf->table_bytes()) / (1 << 20));
  std::printf("%s (%zu tris), %zu points, %.1f rays/point; baseline = fastest raw path (%s)\n", loaded ? argv[3] : "room", mesh.triangles.size(),
              sub.size(), double(nrays) / double(sub.size()), best_name.c_str());
  std::printf("raw / cache: %.2f (wall), %.2f (CPU)   target <= 2\n", best.wall / cache.wall, best.cpu / cache.cpu);
  double best_wall = 0;
  for (size_t i = 1; i < paths.size(); ++i) best_wall = std::max(best_wall, paths[i].rate.wall);
  std::printf("raw / cache, wall, against the fastest raw path by wall: %.2f\n", best_wall / cache.wall);
  return 0;
}
