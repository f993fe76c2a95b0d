#include "render/gbuffer.h"

#include <algorithm>
#include <numeric>
#include <stdexcept>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/rng.h"
#include "iif/registry.h"

namespace iif {

SubpixelPattern parse_subpixel_pattern(const std::string& name) {
  if (name == "centre") return SubpixelPattern::Centre;
  if (name == "uniform") return SubpixelPattern::Uniform;
  if (name == "stratified") return SubpixelPattern::Stratified;
  throw std::invalid_argument("unknown sub-pixel pattern '" + name + "' (expected centre, uniform or stratified)");
}

const char* to_string(SubpixelPattern pattern) {
  switch (pattern) {
    case SubpixelPattern::Centre: return "centre";
    case SubpixelPattern::Uniform: return "uniform";
    case SubpixelPattern::Stratified: return "stratified";
  }
  return "?";
}

int stratified_side(int spp) {
  int m = 1;
  while (m * m < spp) ++m;
  if (m * m != spp)
    throw std::invalid_argument("stratified sub-pixel samples need a square spp (1, 4, 9, 16, ...), got " +
                                std::to_string(spp));
  return m;
}

namespace {

void check_sampling(const Camera& camera, int spp, SubpixelPattern pattern) {
  if (camera.width <= 0 || camera.height <= 0) throw std::invalid_argument("render_gbuffer: camera has no pixels");
  if (spp < 1) throw std::invalid_argument("render_gbuffer: spp must be >= 1");
  if (pattern == SubpixelPattern::Stratified) stratified_side(spp);
}

}  // namespace

void trace_gbuffer_row(const RayScene& rays, const Camera& camera, int y, int spp, SubpixelPattern pattern,
                       uint64_t seed, GSample* out) {
  trace_gbuffer_span(rays, camera, y, 0, camera.width, spp, pattern, seed, out);
}

void trace_gbuffer_span(const RayScene& rays, const Camera& camera, int y, int x0, int x1, int spp,
                        SubpixelPattern pattern, uint64_t seed, GSample* out) {
  check_sampling(camera, spp, pattern);
  const int W = camera.width;
  if (y < 0 || y >= camera.height || x0 < 0 || x1 > W || x0 > x1)
    throw std::invalid_argument("trace_gbuffer_span: pixels outside the image");
  const int side = pattern == SubpixelPattern::Stratified ? stratified_side(spp) : 1;
  const float inv_side = 1.0f / float(side);
  // Traced: [a0, a1), the span widened to the whole-row trace's packet boundaries, so that every
  // ray goes to Embree in the same packet as in trace_gbuffer_row (ray_scene.h: ties).
  const int step = int(RayScene::kPacket / std::gcd(RayScene::kPacket, size_t(spp)));
  const int a0 = x0 - x0 % step, a1 = std::min(W, (x1 + step - 1) / step * step);
  std::vector<Ray> batch(size_t(a1 - a0) * spp);
  std::vector<Hit> hits(batch.size());
  for (int x = a0; x < a1; ++x) {
    // The stream depends only on (seed, pixel), so the result is independent of scheduling.
    Pcg32 rng(mix_seed(seed, uint64_t(y) * uint64_t(W) + uint64_t(x)), 0x6275666665ull);
    for (int s = 0; s < spp; ++s) {
      float u = x + 0.5f, v = y + 0.5f;
      if (pattern == SubpixelPattern::Uniform) {
        u = x + rng.uniform();
        v = y + rng.uniform();
      } else if (pattern == SubpixelPattern::Stratified) {
        u = x + (float(s % side) + rng.uniform()) * inv_side;
        v = y + (float(s / side) + rng.uniform()) * inv_side;
      }
      batch[size_t(x - a0) * spp + s] = camera.ray(u, v);
    }
  }
  rays.intersect_many(batch.data(), hits.data(), batch.size());
  const Mesh& mesh = rays.mesh();
  const bool have_ids = mesh.object_id.size() == mesh.triangles.size();
  const size_t first = size_t(x0 - a0) * spp, count = size_t(x1 - x0) * spp;
  for (size_t i = first; i < first + count; ++i) {
    const Hit& h = hits[i];
    GSample& s = out[i - first];
    if (!h.valid) {
      s = GSample{};
      continue;
    }
    s.position = rays.hit_position(h);
    // Shading normal: the geometric normal turned towards the viewer (meshes of scanned or
    // modelled rooms are not consistently wound, and every stage shades the visible side).
    s.normal = dot(h.ng, batch[i].dir) > 0 ? -h.ng : h.ng;
    s.prim = int32_t(h.prim);
    s.object = have_ids ? mesh.object_id[h.prim] : -1;
  }
}

GBuffer render_gbuffer(const RayScene& rays, const Camera& camera, int spp, SubpixelPattern pattern, uint64_t seed) {
  check_sampling(camera, spp, pattern);
  GBuffer g;
  g.width = camera.width;
  g.height = camera.height;
  g.spp = spp;
  g.samples.resize(size_t(g.width) * g.height * spp);
  // One row per task: enough work to amortise the task and FTZ/DAZ setup, rows are independent.
  tbb::parallel_for(tbb::blocked_range<int>(0, g.height), [&](const tbb::blocked_range<int>& range) {
    FtzDazScope ftz;
    for (int y = range.begin(); y < range.end(); ++y)
      trace_gbuffer_row(rays, camera, y, spp, pattern, seed, &g.samples[size_t(y) * g.width * spp]);
  });
  return g;
}

void trace_view_rows(const RayScene& rays, const Camera& camera, const SubpixelSampling& sampling, size_t view,
                     const std::function<void(int y, const GSample* row)>& shade) {
  check_sampling(camera, sampling.spp, sampling.pattern);
  const uint64_t seed = mix_seed(sampling.seed, view);
  tbb::parallel_for(tbb::blocked_range<int>(0, camera.height), [&](const tbb::blocked_range<int>& range) {
    FtzDazScope ftz;
    std::vector<GSample> row(size_t(camera.width) * size_t(sampling.spp));
    for (int y = range.begin(); y < range.end(); ++y) {
      trace_gbuffer_row(rays, camera, y, sampling.spp, sampling.pattern, seed, row.data());
      shade(y, row.data());
    }
  });
}

size_t PixelMask::pixels() const {
  size_t n = 0;
  for (uint8_t b : on) n += b != 0;
  return n;
}

namespace {

// Calls f(x0, x1) for each run [x0, x1) of consecutive set bytes of on[0 .. width), in order.
template <class F>
void for_each_run(const uint8_t* on, int width, F&& f) {
  for (int x0 = 0; x0 < width;) {
    if (!on[x0]) {
      ++x0;
      continue;
    }
    int x1 = x0 + 1;
    while (x1 < width && on[x1]) ++x1;
    f(x0, x1);
    x0 = x1;
  }
}

}  // namespace

void trace_view_runs(const RayScene& rays, const Camera& camera, const SubpixelSampling& sampling, size_t view,
                     const PixelMask& mask, const std::function<void(int y, int x0, int x1, const GSample* row)>& shade) {
  check_sampling(camera, sampling.spp, sampling.pattern);
  if (mask.width != camera.width || mask.height != camera.height || mask.on.size() != size_t(mask.width) * mask.height)
    throw std::invalid_argument("trace_view_runs: the pixel mask is not the camera's size");
  const uint64_t seed = mix_seed(sampling.seed, view);
  tbb::parallel_for(tbb::blocked_range<int>(0, camera.height), [&](const tbb::blocked_range<int>& range) {
    FtzDazScope ftz;
    std::vector<GSample> row;
    for (int y = range.begin(); y < range.end(); ++y)
      for_each_run(&mask.on[size_t(y) * size_t(mask.width)], mask.width, [&](int x0, int x1) {
        row.resize(size_t(x1 - x0) * size_t(sampling.spp));
        trace_gbuffer_span(rays, camera, y, x0, x1, sampling.spp, sampling.pattern, seed, row.data());
        shade(y, x0, x1, row.data());
      });
  });
}

bool trace_view_row_masked(const RayScene& rays, const Camera& camera, const SubpixelSampling& sampling, size_t view,
                           int y, const uint8_t* on, GSample* out) {
  const uint64_t seed = mix_seed(sampling.seed, view);
  bool any = false;
  for_each_run(on, camera.width, [&](int x0, int x1) {
    trace_gbuffer_span(rays, camera, y, x0, x1, sampling.spp, sampling.pattern, seed, out + size_t(x0) * sampling.spp);
    any = true;
  });
  return any;
}

GBuffer render_gbuffer(const RayScene& rays, const Camera& camera, int spp, bool jitter, uint64_t seed) {
  const bool centre_only = spp == 1 && !jitter;
  return render_gbuffer(rays, camera, spp, centre_only ? SubpixelPattern::Centre : SubpixelPattern::Uniform, seed);
}

void GBuffers::serialize(Writer& w) const {
  w.pod<uint64_t>(views.size());
  for (const auto& v : views) {
    w.pod<int32_t>(v.width);
    w.pod<int32_t>(v.height);
    w.pod<int32_t>(v.spp);
    w.vec(v.samples);
  }
}

std::shared_ptr<const GBuffers> GBuffers::deserialize(Reader& r) {
  auto out = std::make_shared<GBuffers>();
  auto n = r.pod<uint64_t>();
  if (n > r.remaining()) throw FormatError("GBuffers: view count exceeds data");
  out->views.resize(n);
  for (auto& v : out->views) {
    v.width = r.pod<int32_t>();
    v.height = r.pod<int32_t>();
    v.spp = r.pod<int32_t>();
    v.samples = r.vec<GSample>();
    if (v.width < 0 || v.height < 0 || v.spp < 1 ||
        v.samples.size() != size_t(v.width) * size_t(v.height) * size_t(v.spp))
      throw FormatError("GBuffers: sample count does not match width x height x spp");
  }
  return out;
}

IIF_REGISTER_TYPE(GBuffers);

}  // namespace iif
