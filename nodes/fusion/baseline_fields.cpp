#include "fusion/baseline_fields.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <unordered_map>

#include <tbb/parallel_for.h>

#include "core/image_serialize.h"

namespace iif {
namespace {

constexpr int C5 = kCandidateChannels;


float read_or(const Image& im, int x, int y, int c, float fallback) {
  return im.empty() ? fallback : im.at(x, y, c);
}

MaterialSample sample_from_maps(const ViewMaps& m, int x, int y) {
  MaterialSample s;
  s.albedo = rgb_at(m.albedo, x, y);
  s.roughness = m.roughness.at(x, y);
  s.metallic = m.metallic.at(x, y);
  for (int c = 0; c < 3; ++c) s.albedo_scale[c] = read_or(m.albedo_scale, x, y, c, 0.01f);
  s.roughness_scale = read_or(m.roughness_scale, x, y, 0, 0.01f);
  s.metallic_scale = read_or(m.metallic_scale, x, y, 0, 0.01f);
  return s;
}

MaterialSample sample_from_mean(const double* sum, double count) {
  MaterialSample s;
  if (count <= 0) return s;
  s.albedo = {float(sum[0] / count), float(sum[1] / count), float(sum[2] / count)};
  s.roughness = float(sum[3] / count);
  s.metallic = float(sum[4] / count);
  return s;
}

struct Registrar {
  Registrar() {
    MaterialField::register_kind("per_view_maps", &PerViewMapsField::load);
    MaterialField::register_kind("per_object", &PerObjectField::load);
    MaterialField::register_kind("voxel_mean", &VoxelMeanField::load);
  }
};
const Registrar registrar;

}  // namespace

// ---------------------------------------------------------------------------- per_view_maps

void PerViewMapsField::query(int view, const Vec3f* points, const int32_t*, size_t n, MaterialSample* out) const {
  for (size_t i = 0; i < n; ++i) {
    out[i] = MaterialSample{};
    auto has_maps = [&](size_t v) { return maps.views[v].albedo.width > 0; };  // else no candidates there
    auto lookup = [&](size_t v, bool depth_test) {
      if (!has_maps(v)) return false;
      const Camera& cam = cameras[v];
      Vec2f uv;
      if (!cam.project(points[i], uv)) return false;
      const int x = int(std::floor(uv.x)), y = int(std::floor(uv.y));
      if (x < 0 || y < 0 || x >= cam.width || y >= cam.height) {
        if (depth_test) return false;
        // Requested view, point just outside the frame (a jittered edge sample): clamp.
      }
      const int cx = std::clamp(x, 0, cam.width - 1), cy = std::clamp(y, 0, cam.height - 1);
      if (depth_test) {
        const float z = cam.c2w.rigid_inverse().transform_point(points[i]).z;
        const float d = depth[v].at(cx, cy);
        if (!(std::fabs(z - d) <= 0.02f * z)) return false;
      }
      out[i] = sample_from_maps(maps.views[v], cx, cy);
      return true;
    };
    if (view >= 0 && size_t(view) < cameras.size() && has_maps(size_t(view))) {
      lookup(size_t(view), false);
      continue;
    }
    bool found = false;
    for (size_t v = 0; v < cameras.size() && !found; ++v) found = lookup(v, true);
    for (size_t v = 0; v < cameras.size() && !found; ++v) {
      Vec2f uv;
      if (cameras[v].project(points[i], uv) && uv.x >= 0 && uv.y >= 0 && uv.x < cameras[v].width &&
          uv.y < cameras[v].height)
        found = lookup(v, false);
    }
  }
}

void PerViewMapsField::serialize(Writer& w) const {
  w.str(kind());
  w.str(label);
  w.vec(cameras);
  w.pod<uint64_t>(depth.size());
  for (const auto& d : depth) serialize_image(w, d);
  maps.serialize(w);
}

std::shared_ptr<const MaterialField> PerViewMapsField::load(Reader& r) {
  auto f = std::make_shared<PerViewMapsField>();
  f->label = r.str();
  f->cameras = r.vec<Camera>();
  auto n = r.pod<uint64_t>();
  if (n != f->cameras.size()) throw FormatError("per_view_maps: depth count does not match cameras");
  for (uint64_t i = 0; i < n; ++i) f->depth.push_back(deserialize_image(r, "MaterialField"));
  auto maps = MaterialMaps::deserialize(r);
  f->maps.views = maps->views;
  if (f->maps.views.size() != n) throw FormatError("per_view_maps: map count does not match cameras");
  for (size_t v = 0; v < n; ++v) {
    const Image& albedo = f->maps.views[v].albedo;
    if (albedo.width == 0) continue;  // a view without candidates
    if (albedo.width != f->cameras[v].width || albedo.height != f->cameras[v].height || !f->depth[v].same_size(albedo))
      throw FormatError("per_view_maps: map size does not match camera");
  }
  return f;
}

// ---------------------------------------------------------------------------- per_object

void PerObjectField::query(int, const Vec3f*, const int32_t* obj, size_t n, MaterialSample* out) const {
  for (size_t i = 0; i < n; ++i) {
    out[i] = means.at(obj ? obj[i] : -1);
  }
}

void PerObjectField::serialize(Writer& w) const {
  w.str(kind());
  w.vec(means.objects);
  w.pod(means.fallback);
}

std::shared_ptr<const MaterialField> PerObjectField::load(Reader& r) {
  auto f = std::make_shared<PerObjectField>();
  f->means.objects = r.vec<MaterialSample>();
  f->means.fallback = r.pod<MaterialSample>();
  return f;
}

// ---------------------------------------------------------------------------- voxel_mean

uint64_t VoxelMeanField::key_of(const Vec3f& p) const {
  auto cell = [&](float x, float o) {
    const float c = std::floor((x - o) / voxel_size);
    return uint64_t(std::clamp(c, 0.0f, float((1 << 21) - 1)));
  };
  return (cell(p.x, origin.x) << 42) | (cell(p.y, origin.y) << 21) | cell(p.z, origin.z);
}

void VoxelMeanField::query(int, const Vec3f* points, const int32_t* obj, size_t n, MaterialSample* out) const {
  auto find = [&](uint64_t key) -> const MaterialSample* {
    auto it = std::lower_bound(keys.begin(), keys.end(), key);
    return (it != keys.end() && *it == key) ? &values[size_t(it - keys.begin())] : nullptr;
  };
  for (size_t i = 0; i < n; ++i) {
    if (const MaterialSample* s = find(key_of(points[i]))) {
      out[i] = *s;
      continue;
    }
    // Empty voxel (a point no training pixel hit): average the occupied 26-neighbourhood.
    double sum[C5] = {0};
    int found = 0;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const Vec3f q = points[i] + Vec3f(float(dx), float(dy), float(dz)) * voxel_size;
          if (const MaterialSample* s = find(key_of(q))) {
            for (int c = 0; c < 3; ++c) sum[c] += s->albedo[c];
            sum[3] += s->roughness;
            sum[4] += s->metallic;
            ++found;
          }
        }
    if (found)
      out[i] = sample_from_mean(sum, found);
    else
      out[i] = per_object.at(obj ? obj[i] : -1);
  }
}

void VoxelMeanField::serialize(Writer& w) const {
  w.str(kind());
  w.pod(origin);
  w.pod(voxel_size);
  w.vec(keys);
  w.vec(values);
  w.vec(per_object.objects);
  w.pod(per_object.fallback);
}

std::shared_ptr<const MaterialField> VoxelMeanField::load(Reader& r) {
  auto f = std::make_shared<VoxelMeanField>();
  f->origin = r.pod<Vec3f>();
  f->voxel_size = r.pod<float>();
  f->keys = r.vec<uint64_t>();
  f->values = r.vec<MaterialSample>();
  f->per_object.objects = r.vec<MaterialSample>();
  f->per_object.fallback = r.pod<MaterialSample>();
  if (f->keys.size() != f->values.size() || !(f->voxel_size > 0) || !std::is_sorted(f->keys.begin(), f->keys.end()))
    throw FormatError("voxel_mean: inconsistent voxel table");
  return f;
}

// ---------------------------------------------------------------------------- builders

std::shared_ptr<PerViewMapsField> per_view_field(const Scene& scene, const GBuffers& g, std::string label,
                                                 MaterialMaps maps) {
  auto f = std::make_shared<PerViewMapsField>();
  f->label = std::move(label);
  for (const auto& v : scene.views) f->cameras.push_back(v.camera);
  f->depth = gbuffer_depths(scene, g);
  f->maps.views = std::move(maps.views);
  return f;
}

std::vector<Image> gbuffer_depths(const Scene& scene, const GBuffers& g) {
  if (g.views.size() != scene.views.size())
    throw std::invalid_argument("gbuffers hold " + std::to_string(g.views.size()) + " views, the scene " +
                                std::to_string(scene.views.size()));
  std::vector<Image> out(g.views.size());
  for (size_t v = 0; v < g.views.size(); ++v) {
    const GBuffer& gb = g.views[v];
    const Mat4 w2c = scene.views[v].camera.c2w.rigid_inverse();
    out[v] = Image(gb.width, gb.height, 1, std::numeric_limits<float>::infinity());
    for (int y = 0; y < gb.height; ++y)
      for (int x = 0; x < gb.width; ++x) {
        // The nearest valid sample of the pixel: at depth discontinuities that is the front surface.
        for (int s = 0; s < gb.spp; ++s)
          if (gb.at(x, y, s).valid())
            out[v].at(x, y) = std::min(out[v].at(x, y), w2c.transform_point(gb.at(x, y, s).position).z);
      }
  }
  return out;
}

MaterialMaps raw_candidate_maps(const Candidates& c, int k) {
  if (k < 0 || k >= c.K)
    throw std::invalid_argument("candidate index " + std::to_string(k) + " out of range [0, " + std::to_string(c.K) + ")");
  MaterialMaps maps;
  for (size_t v = 0; v < c.views.size(); ++v) {
    const int W = c.views[v].width, H = c.views[v].height;
    ViewMaps m = ViewMaps::zeros(W, H);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        const uint8_t* p = c.pixel(v, k, x, y);
        for (int ch = 0; ch < 3; ++ch) {
          m.albedo.at(x, y, ch) = Candidates::decode(p[ch]);
          m.albedo_scale.at(x, y, ch) = 0.01f;
        }
        m.roughness.at(x, y) = Candidates::decode(p[3]);
        m.metallic.at(x, y) = Candidates::decode(p[4]);
        m.roughness_scale.at(x, y) = m.metallic_scale.at(x, y) = 0.01f;
      }
    maps.views.push_back(std::move(m));
  }
  return maps;
}

ObjectMeans per_object_mean(const Candidates& c, const Segments& s, int num_objects) {
  check_segment_maps(c, s, "per_object_mean");
  std::vector<double> sums(size_t(num_objects) * C5, 0.0), counts(num_objects, 0.0);
  for (size_t v = 0; v < c.views.size(); ++v) {  // serial, fixed order: deterministic sums
    const int W = c.views[v].width;
    const auto& ps = s.pixel_segment[v];
    for (size_t p = 0; p < ps.size(); ++p) {
      if (ps[p] < 0) continue;
      const int o = s.segments[ps[p]].object;
      if (o < 0 || o >= num_objects) continue;
      for (int k = 0; k < c.K; ++k) {
        const uint8_t* px = c.pixel(v, k, int(p % W), int(p / W));
        for (int ch = 0; ch < C5; ++ch) sums[size_t(o) * C5 + ch] += Candidates::decode(px[ch]);
      }
      counts[o] += c.K;
    }
  }
  ObjectMeans f;
  double all[C5] = {0}, all_n = 0;
  for (int o = 0; o < num_objects; ++o) {
    f.objects.push_back(sample_from_mean(&sums[size_t(o) * C5], counts[o]));
    for (int ch = 0; ch < C5; ++ch) all[ch] += sums[size_t(o) * C5 + ch];
    all_n += counts[o];
  }
  f.fallback = sample_from_mean(all, all_n);
  return f;
}

std::shared_ptr<VoxelMeanField> voxel_mean(const Candidates& c, const Segments& s, const GBuffers& g, int num_objects,
                                           float voxel_size) {
  if (g.views.size() != c.views.size()) throw std::invalid_argument("voxel_mean: G-buffer / candidate view mismatch");
  auto f = std::make_shared<VoxelMeanField>();
  f->per_object = per_object_mean(c, s, num_objects);
  Vec3f lo(std::numeric_limits<float>::infinity()), hi(-std::numeric_limits<float>::infinity());
  for (const auto& gb : g.views)
    for (const auto& smp : gb.samples)
      if (smp.valid()) lo = vmin(lo, smp.position), hi = vmax(hi, smp.position);
  if (!(lo.x <= hi.x)) {  // nothing hit: an empty grid falls back to the per-object means
    f->origin = Vec3f(0);
    f->voxel_size = voxel_size > 0 ? voxel_size : 1.0f;
    return f;
  }
  const float extent = std::max(max_component(hi - lo), 1e-6f);
  f->voxel_size = voxel_size > 0 ? voxel_size : extent / 128.0f;
  f->origin = lo - Vec3f(f->voxel_size);  // one voxel of margin so neighbours stay >= 0

  // Per view, in parallel: voxel -> (sums, count); then merged in view order (deterministic).
  struct Acc {
    double sum[C5] = {0};
    double n = 0;
  };
  std::vector<std::vector<std::pair<uint64_t, Acc>>> per_view(g.views.size());
  tbb::parallel_for(size_t(0), g.views.size(), [&](size_t v) {
    const GBuffer& gb = g.views[v];
    if (!c.has_view(v)) return;  // no candidates (an exposure bracket): nothing to average
    if (gb.width != c.views[v].width || gb.height != c.views[v].height)
      throw std::invalid_argument("voxel_mean: view " + std::to_string(v) + " G-buffer and candidates differ in size");
    std::unordered_map<uint64_t, Acc> acc;
    for (int y = 0; y < gb.height; ++y)
      for (int x = 0; x < gb.width; ++x) {
        double pix[C5] = {0};
        for (int k = 0; k < c.K; ++k) {
          const uint8_t* px = c.pixel(v, k, x, y);
          for (int ch = 0; ch < C5; ++ch) pix[ch] += Candidates::decode(px[ch]);
        }
        for (int sm = 0; sm < gb.spp; ++sm) {
          const GSample& smp = gb.at(x, y, sm);
          if (!smp.valid()) continue;
          Acc& a = acc[f->key_of(smp.position)];
          for (int ch = 0; ch < C5; ++ch) a.sum[ch] += pix[ch];
          a.n += c.K;
        }
      }
    per_view[v].assign(acc.begin(), acc.end());
    std::sort(per_view[v].begin(), per_view[v].end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  });
  std::vector<std::pair<uint64_t, Acc>> all;
  for (auto& pv : per_view) all.insert(all.end(), pv.begin(), pv.end());
  std::stable_sort(all.begin(), all.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (size_t i = 0; i < all.size();) {
    Acc total;
    size_t j = i;
    for (; j < all.size() && all[j].first == all[i].first; ++j) {
      for (int ch = 0; ch < C5; ++ch) total.sum[ch] += all[j].second.sum[ch];
      total.n += all[j].second.n;
    }
    f->keys.push_back(all[i].first);
    f->values.push_back(sample_from_mean(total.sum, total.n));
    i = j;
  }
  return f;
}

}  // namespace iif
