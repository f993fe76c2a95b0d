#include "render/path_tracer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <stdexcept>
#include <string>

namespace iif {
namespace {

constexpr int kTile = 16;

}  // namespace

PathTracer::PathTracer(const RayScene& rays, const MaterialSource& materials, const Emitters& emitters)
    : rays_(rays), materials_(materials), emitters_(emitters) {
  const Mesh& mesh = rays.mesh();
  if (emitters.triangles.size() != emitters.radiance.size())
    throw std::invalid_argument("PathTracer: " + std::to_string(emitters.triangles.size()) + " emitter triangles but " +
                                std::to_string(emitters.radiance.size()) + " radiance values");
  emitter_of_prim_.assign(mesh.triangles.size(), -1);
  const size_t n = emitters.triangles.size();
  emitter_area_.resize(n);
  std::vector<double> power(n);
  double total = 0;
  for (size_t e = 0; e < n; ++e) {
    uint32_t prim = emitters.triangles[e];
    if (prim >= mesh.triangles.size())
      throw std::invalid_argument("PathTracer: emitter triangle " + std::to_string(prim) + " out of range");
    if (!is_finite(emitters.radiance[e]))
      throw std::invalid_argument("PathTracer: emitter " + std::to_string(e) + " has non-finite radiance");
    emitter_of_prim_[prim] = int32_t(e);
    emitter_area_[e] = triangle_area(mesh, prim);
    power[e] = std::max(0.0, double(luminance(emitters.radiance[e]))) * emitter_area_[e];
    total += power[e];
  }
  emitter_total_ = float(total);
  emitter_cdf_.assign(n, 1.0f);
  emitter_pmf_.assign(n, 0.0f);
  if (total > 0) {
    double acc = 0;
    for (size_t e = 0; e < n; ++e) {
      acc += power[e];
      emitter_pmf_[e] = float(power[e] / total);
      emitter_cdf_[e] = float(acc / total);
    }
    emitter_cdf_.back() = 1.0f;
  }
}

float PathTracer::emitter_pdf(int32_t e, float dist2, float cos_light) const {
  if (emitter_total_ <= 0 || cos_light <= 0 || emitter_area_[e] <= 0) return 0;
  return emitter_pmf_[e] / emitter_area_[e] * dist2 / cos_light;
}

Vec3f PathTracer::sample_emitter(const Vec3f& origin, float u_pick, float u1, float u2, Vec3f& wi, float& dist,
                                 float& pdf) const {
  pdf = 0;
  if (emitter_total_ <= 0) return Vec3f(0.0f);
  auto it = std::upper_bound(emitter_cdf_.begin(), emitter_cdf_.end(), u_pick);
  size_t e = std::min(size_t(it - emitter_cdf_.begin()), emitter_cdf_.size() - 1);
  if (emitter_pmf_[e] <= 0) return Vec3f(0.0f);
  const Mesh& mesh = rays_.mesh();
  const auto& t = mesh.triangles[emitters_.triangles[e]];
  // Uniform point on the triangle (square-root parametrisation).
  float su = std::sqrt(u1);
  float b0 = 1.0f - su, b1 = u2 * su;
  Vec3f q = mesh.positions[t[0]] * b0 + mesh.positions[t[1]] * b1 + mesh.positions[t[2]] * (1.0f - b0 - b1);
  Vec3f d = q - origin;
  float dist2 = dot(d, d);
  if (!(dist2 > 0)) return Vec3f(0.0f);
  dist = std::sqrt(dist2);
  wi = d / dist;
  float cos_light = std::abs(dot(rays_.triangle_normal(emitters_.triangles[e]), wi));  // double-sided
  pdf = emitter_pdf(int32_t(e), dist2, cos_light);
  if (!(pdf > 0) || !std::isfinite(pdf)) {
    pdf = 0;
    return Vec3f(0.0f);
  }
  return emitters_.radiance[e];
}

Vec3f PathTracer::trace(const Ray& primary, const PathTracerOptions& opt, PathSampleStream& numbers,
                        RenderStats& stats) const {
  using Strategy = PathTracerOptions::Strategy;
  const bool use_nee = opt.strategy != Strategy::BrdfOnly && emitter_total_ > 0;
  const bool emitter_hits_count = opt.strategy != Strategy::NeeOnly || !use_nee;
  const float eps = rays_.scene_epsilon();
  const Mesh& mesh = rays_.mesh();
  const bool have_ids = mesh.object_id.size() == mesh.triangles.size();

  Vec3f L(0.0f), beta(1.0f);
  Ray ray = primary;
  float prev_pdf = 0;  // solid-angle pdf of the BRDF sample that produced `ray`; 0 for the camera ray
  for (int bounce = 0;; ++bounce) {
    Hit hit = rays_.intersect(ray);
    ++stats.closest_rays;
    if (!hit.valid) {
      L += beta * opt.background;  // the sky is not light-sampled: full weight
      break;
    }
    Vec3f p = rays_.hit_position(hit);
    Vec3f wo = -ray.dir;
    Vec3f n = dot(hit.ng, wo) < 0 ? -hit.ng : hit.ng;  // the side the ray arrived from
    float cos_o = dot(n, wo);

    int32_t e = emitter_of_prim_[hit.prim];
    if (e >= 0) {
      const Vec3f& Le = emitters_.radiance[e];
      if (bounce == 0) {
        L += beta * Le;
      } else if (emitter_hits_count) {
        float w = 1.0f;
        if (use_nee && opt.strategy == Strategy::Mis)
          w = power_heuristic(prev_pdf, emitter_pdf(e, hit.t * hit.t, std::max(cos_o, 0.0f)));
        L += beta * Le * w;
      }
    }
    if (bounce >= opt.max_depth) break;

    BrdfParams mat = materials_.at(p, hit.prim, have_ids ? mesh.object_id[hit.prim] : -1);
    Vec3f origin = p + n * eps;  // leave on the side of the viewer; wi is on that side too

    if (use_nee) {
      Vec3f wi;
      float dist = 0, pdf_light = 0;
      const float u_pick = numbers.next1d();
      const Vec2f u = numbers.next2d();
      Vec3f Le = sample_emitter(origin, u_pick, u.x, u.y, wi, dist, pdf_light);
      float nl = dot(n, wi);
      if (pdf_light > 0 && nl > 0) {
        float pdf_brdf = 0;
        Vec3f f = brdf_eval_pdf(mat, n, wo, wi, pdf_brdf);
        if (max_component(f) > 0) {
          ++stats.shadow_rays;
          if (!rays_.occluded(origin, wi, dist * (1.0f - 1e-4f) - eps)) {
            float w = opt.strategy == Strategy::Mis ? power_heuristic(pdf_light, pdf_brdf) : 1.0f;
            L += beta * f * Le * (nl * w / pdf_light);
          }
        }
      }
    }

    BrdfSample bs;
    const Vec2f u = numbers.next2d();
    const float u_lobe = numbers.next1d();
    if (!brdf_sample(mat, n, wo, u.x, u.y, u_lobe, bs)) break;
    beta *= bs.weight;
    prev_pdf = bs.pdf;
    if (!(max_component(beta) > 0)) break;

    if (bounce + 1 >= opt.rr_depth) {
      float q = std::min(0.95f, max_component(beta));
      if (numbers.next1d() >= q) break;
      beta = beta / q;
    }
    ray = Ray{origin, bs.wi};
  }
  if (opt.clamp_radiance > 0) {
    float m = max_component(L);
    if (m > opt.clamp_radiance) L = L * (opt.clamp_radiance / m);
  }
  return is_finite(L) ? L : Vec3f(0.0f);
}

Vec3f PathTracer::radiance(const Ray& ray, const PathTracerOptions& options, uint64_t stream) const {
  Pcg32 rng(mix_seed(options.seed, stream), stream);
  RandomStream numbers(rng);
  RenderStats stats;
  return trace(ray, options, numbers, stats);
}

Image PathTracer::render(const Camera& camera, const PathTracerOptions& opt, int view_index, RenderStats* stats) const {
  if (camera.width <= 0 || camera.height <= 0) throw std::invalid_argument("PathTracer::render: camera has no pixels");
  if (opt.spp < 1 || opt.max_depth < 0) throw std::invalid_argument("PathTracer::render: need spp >= 1, max_depth >= 0");
  const int W = camera.width, H = camera.height;
  Image img(W, H, 3);
  const int tiles_x = (W + kTile - 1) / kTile, tiles_y = (H + kTile - 1) / kTile;
  std::atomic<uint64_t> closest{0}, shadow{0};  // integer sums: order does not matter
  tbb::parallel_for(tbb::blocked_range<int>(0, tiles_x * tiles_y, 1), [&](const tbb::blocked_range<int>& range) {
    FtzDazScope ftz;
    RenderStats local;
    for (int tile = range.begin(); tile < range.end(); ++tile) {
      int x0 = (tile % tiles_x) * kTile, y0 = (tile / tiles_x) * kTile;
      for (int y = y0; y < std::min(H, y0 + kTile); ++y)
        for (int x = x0; x < std::min(W, x0 + kTile); ++x) {
          const uint64_t pixel = uint64_t(y) * uint64_t(W) + uint64_t(x);
          const uint64_t seed = mix_seed(opt.seed, uint64_t(view_index), pixel);
          Vec3f sum(0.0f);
          if (opt.sampler == PathTracerOptions::Sampler::Sobol) {
            SobolStream numbers(seed);
            for (int s = 0; s < opt.spp; ++s) {
              numbers.start(uint32_t(s));
              const Vec2f jitter = numbers.next2d();
              sum += trace(camera.ray(x + jitter.x, y + jitter.y), opt, numbers, local);
            }
          } else {
            Pcg32 rng(seed, pixel);
            RandomStream numbers(rng);
            for (int s = 0; s < opt.spp; ++s) {
              const Vec2f jitter = numbers.next2d();
              sum += trace(camera.ray(x + jitter.x, y + jitter.y), opt, numbers, local);
            }
          }
          set_rgb(img, x, y, sum / float(opt.spp));
        }
    }
    closest += local.closest_rays;
    shadow += local.shadow_rays;
  });
  if (stats) {
    stats->closest_rays += closest.load();
    stats->shadow_rays += shadow.load();
  }
  return img;
}

}  // namespace iif
