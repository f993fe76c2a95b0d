#include "learn/ngp_problem.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace iif {

RaySampler jittered_ray_sampler(const Scene& scene, const RayScene& rays) {
  const Scene* sc = &scene;
  const RayScene* rs = &rays;
  return [sc, rs](const RayRequest* req, size_t n, RayHit* out) {
    // Chunks of Embree's batch size amortise the per-task vectors; the result does not depend on
    // the chunking (each ray is cast on its own).
    constexpr size_t kChunk = 1024;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, (n + kChunk - 1) / kChunk), [&](const tbb::blocked_range<size_t>& r) {
      std::vector<Ray> ray(kChunk);
      std::vector<Hit> hit(kChunk);
      for (size_t c = r.begin(); c < r.end(); ++c) {
        const size_t b = c * kChunk, m = std::min(n - b, kChunk);
        for (size_t i = 0; i < m; ++i) ray[i] = sc->views[req[b + i].view].camera.ray(req[b + i].u, req[b + i].v);
        rs->intersect_many(ray.data(), hit.data(), m);
        const auto& obj = rs->mesh().object_id;
        for (size_t i = 0; i < m; ++i) {
          RayHit& o = out[b + i];
          o.valid = hit[i].valid;
          if (!o.valid) continue;
          o.position = ray[i].origin + ray[i].dir * hit[i].t;
          o.object = hit[i].prim < obj.size() ? obj[hit[i].prim] : -1;
        }
      }
    });
  };
}

RaySampler gbuffer_ray_sampler(const GBuffers& gbuffers) {
  const GBuffers* gb = &gbuffers;
  return [gb](const RayRequest* req, size_t n, RayHit* out) {
    for (size_t i = 0; i < n; ++i) {
      const GBuffer& g = gb->views[req[i].view];
      const GSample& s = g.samples[size_t(req[i].pixel) * size_t(g.spp)];
      out[i] = {s.position, s.object, s.valid()};
    }
  };
}

NgpSceneProblem make_ngp_problem(const Scene& scene, const GBuffers& gbuffers, const Candidates& candidates,
                                 const Segments& segments, const NgpRayOptions& options) {
  const size_t V = scene.views.size();
  if (gbuffers.views.size() != V || candidates.views.size() != V || segments.pixel_segment.size() != V)
    throw std::invalid_argument("inputs disagree on the number of views: scene " + std::to_string(V) + ", gbuffers " +
                                std::to_string(gbuffers.views.size()) + ", candidates " +
                                std::to_string(candidates.views.size()) + ", segments " +
                                std::to_string(segments.pixel_segment.size()));
  check_segment_maps(candidates, segments, "ngp problem");
  const int K = candidates.K;
  const int S = int(segments.size());

  NgpSceneProblem out;
  NgpProblem& problem = out.problem;
  problem.K = K;
  float lo = std::numeric_limits<float>::infinity(), hi = -lo;
  for (size_t v = 0; v < V; ++v) {
    const Camera& cam = scene.views[v].camera;
    const GBuffer& g = gbuffers.views[v];
    const auto& cv = candidates.views[v];
    const size_t HW = size_t(cam.width) * cam.height;
    if (!candidates.has_view(v) && segments.pixel_segment[v].empty()) {  // no candidates, no segments: no rays
      problem.views.push_back({cam.width, cam.height, nullptr, nullptr});
      continue;
    }
    if (g.width != cam.width || g.height != cam.height || cv.width != cam.width || cv.height != cam.height ||
        segments.pixel_segment[v].size() != HW || cv.data.size() != size_t(K) * HW * kCandidateChannels)
      throw std::invalid_argument("view " + std::to_string(v) +
                                  ": gbuffer / candidates / segments resolution differs from the camera's " +
                                  std::to_string(cam.width) + "x" + std::to_string(cam.height));
    problem.views.push_back({cam.width, cam.height, segments.pixel_segment[v].data(), cv.data.data()});
    for (size_t p = 0; p < HW; ++p) {
      const GSample& gs = g.samples[p * size_t(g.spp)];
      const int32_t s = segments.pixel_segment[v][p];
      if (!gs.valid() || s < 0 || s >= S || !is_finite(gs.position)) continue;
      problem.pixels.push_back({uint32_t(v), uint32_t(p)});
      for (int a = 0; a < 3; ++a) lo = std::min(lo, gs.position[a]), hi = std::max(hi, gs.position[a]);
    }
  }
  for (const auto& s : segments.segments) problem.segment_object.push_back(options.check_object ? s.object : -1);
  problem.cube = SceneCube::from_bounds(lo, hi);

  if (options.jittered) {
    out.rays = std::make_unique<RayScene>(scene.mesh);
    problem.sampler = jittered_ray_sampler(scene, *out.rays);
  } else {
    problem.sampler = gbuffer_ray_sampler(gbuffers);
  }
  return out;
}

}  // namespace iif
