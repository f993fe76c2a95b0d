#include "synth/cameras.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/rng.h"
#include "render/gbuffer.h"

namespace iif::synth {

Camera look_at(const Vec3f& eye, const Vec3f& target, int width, int height, float fov_x_deg) {
  Vec3f z = normalize(target - eye);
  Vec3f x = normalize(cross(z, Vec3f(0, 0, 1)));  // right
  Vec3f y = cross(z, x);                            // down
  Camera c;
  c.width = width;
  c.height = height;
  c.fx = c.fy = 0.5f * float(width) / std::tan(0.5f * fov_x_deg * kPi / 180.0f);
  c.cx = 0.5f * float(width);
  c.cy = 0.5f * float(height);
  for (int r = 0; r < 3; ++r) {
    c.c2w(r, 0) = x[r];
    c.c2w(r, 1) = y[r];
    c.c2w(r, 2) = z[r];
    c.c2w(r, 3) = eye[r];
  }
  return c;
}

int Coverage::min_views() const {
  return views_per_object.empty() ? 0 : *std::min_element(views_per_object.begin(), views_per_object.end());
}

namespace {

std::vector<int64_t> count_objects(const RayScene& rays, const Camera& cam, size_t num_objects) {
  GBuffer g = render_gbuffer(rays, cam, 1, false, 0);
  std::vector<int64_t> counts(num_objects, 0);
  for (const GSample& s : g.samples)
    if (s.valid() && s.object >= 0 && size_t(s.object) < num_objects) ++counts[size_t(s.object)];
  return counts;
}

bool in_free_space(const SynthRoom& room, const Vec3f& p, float clearance) {
  for (const auto& o : room.objects) {
    if (o.shell) continue;
    if (p.x > o.lo.x - clearance && p.x < o.hi.x + clearance && p.y > o.lo.y - clearance &&
        p.y < o.hi.y + clearance && p.z > o.lo.z - clearance && p.z < o.hi.z + clearance)
      return false;
  }
  return true;
}

}  // namespace

std::vector<Camera> orbit_cameras(const SynthRoom& room, const CameraPlacementOptions& opt) {
  const Vec3f c = 0.5f * (room.room_lo + room.room_hi);
  const float inset = opt.wall_margin + 0.25f;
  const float rx = std::max(0.1f, 0.5f * (room.room_hi.x - room.room_lo.x) - inset);
  const float ry = std::max(0.1f, 0.5f * (room.room_hi.y - room.room_lo.y) - inset);
  const float mid_h = 0.5f * (opt.min_height + opt.max_height), amp_h = 0.5f * (opt.max_height - opt.min_height);
  std::vector<Camera> cams;
  for (int i = 0; i < opt.views; ++i) {
    const float a = 2.0f * kPi * float(i) / float(opt.views);
    const float z = room.room_lo.z + mid_h + amp_h * std::sin(3.0f * a);
    Vec3f eye{c.x + rx * std::cos(a), c.y + ry * std::sin(a), z};
    // Toward the centre until outside the furniture (0.1 m clear), at most to 30% of the radius.
    for (float s = 1.0f; s > 0.3f && !in_free_space(room, eye, 0.1f); s -= 0.05f)
      eye = {c.x + s * rx * std::cos(a), c.y + s * ry * std::sin(a), z};
    const Vec3f target{c.x - 0.3f * (eye.x - c.x), c.y - 0.3f * (eye.y - c.y), room.room_lo.z + 0.8f};
    cams.push_back(look_at(eye, target, opt.width, opt.height, opt.fov_x_deg));
  }
  return cams;
}

Coverage measure_coverage(const RayScene& rays, const std::vector<Camera>& cameras, size_t num_objects,
                          float min_fraction) {
  Coverage cov;
  cov.views_per_object.assign(num_objects, 0);
  for (const Camera& cam : cameras) {
    cov.pixels.push_back(count_objects(rays, cam, num_objects));
    const double total = double(cam.width) * cam.height;
    for (size_t o = 0; o < num_objects; ++o)
      if (double(cov.pixels.back()[o]) >= min_fraction * total) ++cov.views_per_object[o];
  }
  return cov;
}

std::vector<Camera> place_cameras(const SynthRoom& room, const RayScene& rays, const CameraPlacementOptions& opt,
                                  uint64_t seed) {
  const size_t n_obj = room.objects.size();
  Pcg32 rng(seed, 0xca3e7a);
  const int probe_w = std::min(opt.probe_width, opt.width);
  const int probe_h = std::max(1, int(std::lround(double(opt.height) * probe_w / opt.width)));
  const int wanted = std::max(opt.views * opt.candidates_per_view, int(n_obj) * 4);

  struct Candidate {
    Vec3f eye, forward;
    Vec3f target;
    std::vector<uint8_t> sees;  // per object
    int seen = 0;
  };
  std::vector<Candidate> cands;
  const Vec3f lo = room.room_lo + Vec3f(opt.wall_margin, opt.wall_margin, 0);
  const Vec3f hi = room.room_hi - Vec3f(opt.wall_margin, opt.wall_margin, 0);
  for (int attempt = 0; int(cands.size()) < wanted && attempt < wanted * 50; ++attempt) {
    Vec3f eye{lo.x + (hi.x - lo.x) * rng.uniform(), lo.y + (hi.y - lo.y) * rng.uniform(),
              opt.min_height + (opt.max_height - opt.min_height) * rng.uniform()};
    const auto& obj = room.objects[cands.size() % n_obj];  // aim at every object in turn
    Vec3f target{obj.lo.x + (obj.hi.x - obj.lo.x) * (0.2f + 0.6f * rng.uniform()),
                 obj.lo.y + (obj.hi.y - obj.lo.y) * (0.2f + 0.6f * rng.uniform()),
                 obj.lo.z + (obj.hi.z - obj.lo.z) * (0.2f + 0.6f * rng.uniform())};
    if (!in_free_space(room, eye, 0.25f)) continue;
    Vec3f d = target - eye;
    if (length(d) < 0.5f || std::fabs(normalize(d).z) > 0.9f) continue;
    Candidate c{eye, normalize(d), target, {}, 0};
    Camera probe = look_at(eye, target, probe_w, probe_h, opt.fov_x_deg);
    auto counts = count_objects(rays, probe, n_obj);
    c.sees.resize(n_obj);
    for (size_t o = 0; o < n_obj; ++o) {
      c.sees[o] = double(counts[o]) >= opt.min_fraction * probe_w * probe_h ? 1 : 0;
      c.seen += c.sees[o];
    }
    cands.push_back(std::move(c));
  }

  // Rarity weights: objects few candidates see are served first.
  std::vector<int> available(n_obj, 0);
  for (const auto& c : cands)
    for (size_t o = 0; o < n_obj; ++o) available[o] += c.sees[o];
  std::vector<int> need(n_obj, opt.min_views_per_object);

  std::vector<Camera> out;
  std::vector<const Candidate*> chosen;
  std::vector<uint8_t> used(cands.size(), 0);
  for (int v = 0; v < opt.views && v < int(cands.size()); ++v) {
    double best = -1;
    size_t best_i = 0;
    for (size_t i = 0; i < cands.size(); ++i) {
      if (used[i]) continue;
      const Candidate& c = cands[i];
      double need_score = 0;
      for (size_t o = 0; o < n_obj; ++o)
        if (c.sees[o] && need[o] > 0) need_score += 1.0 / available[o];
      double spread = 10.0;  // distance in pose space to the nearest chosen view
      for (const Candidate* p : chosen)
        spread = std::min(spread, double(length(c.eye - p->eye)) + 1.0 * (1.0 - dot(c.forward, p->forward)));
      double score = need_score * 100.0 + spread + 0.02 * c.seen;
      if (score > best) {
        best = score;
        best_i = i;
      }
    }
    used[best_i] = 1;
    const Candidate& c = cands[best_i];
    chosen.push_back(&c);
    for (size_t o = 0; o < n_obj; ++o)
      if (c.sees[o]) --need[o];
    out.push_back(look_at(c.eye, c.target, opt.width, opt.height, opt.fov_x_deg));
  }
  return out;
}

}  // namespace iif::synth
