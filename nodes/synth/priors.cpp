#include "synth/priors.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

#include "core/image_io.h"
#include "core/rng.h"

namespace iif::synth {

PriorSimOptions PriorSimOptions::none() {
  PriorSimOptions o;
  o.scale_sigma = o.channel_sigma = o.offset_sigma = 0;
  o.shading_max = 0;
  o.tint_sigma = 0;
  o.noise_sigma = 0;
  o.outlier_prob = 0;
  o.rough_scale_sigma = o.rough_bias_sigma = o.rough_noise_sigma = 0;
  o.metal_bias_sigma = o.metal_noise_sigma = o.metal_flip_prob = 0;
  return o;
}

namespace {

// Random-stream tags, so that switching one effect on or off never changes another's draws.
enum Stream : uint64_t { kObject = 1, kTint = 2, kNoise = 3, kShading = 4 };

enum class Outlier { None, Flat, WrongHue, MissingPattern };

struct ObjectError {
  Vec3f gain{1.0f}, offset{0.0f};
  Outlier outlier = Outlier::None;
  Vec3f flat_colour{0.5f};
  float hue_angle = 0;
  float rough_gain = 1, rough_bias = 0, metal_bias = 0;
  bool metal_flip = false;
};

ObjectError draw_object_error(const PriorSimOptions& o, int view, int k, int32_t object) {
  Pcg32 rng(mix_seed(o.seed, mix_seed(uint64_t(view), uint64_t(k), kObject), uint64_t(object + 1)));
  ObjectError e;
  // Draw every number unconditionally (fixed order), then scale by the option: the same seed
  // gives the same error pattern at any strength.
  float g = std::exp(o.scale_sigma * rng.normal());
  for (int c = 0; c < 3; ++c) e.gain[c] = g * std::exp(o.channel_sigma * rng.normal());
  for (int c = 0; c < 3; ++c) e.offset[c] = o.offset_sigma * rng.normal();
  float u_outlier = rng.uniform(), u_type = rng.uniform();
  e.flat_colour = {0.05f + 0.85f * rng.uniform(), 0.05f + 0.85f * rng.uniform(), 0.05f + 0.85f * rng.uniform()};
  e.hue_angle = kPi * (0.5f + rng.uniform());  // 90..270 degrees
  if (u_outlier < o.outlier_prob)
    e.outlier = u_type < 1.0f / 3 ? Outlier::Flat : (u_type < 2.0f / 3 ? Outlier::WrongHue : Outlier::MissingPattern);
  e.rough_gain = std::exp(o.rough_scale_sigma * rng.normal());
  e.rough_bias = o.rough_bias_sigma * rng.normal();
  e.metal_bias = o.metal_bias_sigma * rng.normal();
  e.metal_flip = rng.uniform() < o.metal_flip_prob;
  return e;
}

Vec3f rotate_hue(const Vec3f& c, float angle) {
  const float k = 0.57735026919f;  // unit grey axis (1,1,1)/sqrt(3)
  float cs = std::cos(angle), sn = std::sin(angle);
  Vec3f axis(k);
  Vec3f kxc = cross(axis, c);
  return c * cs + kxc * sn + axis * (dot(axis, c) * (1 - cs));
}

// Smooth per-channel log-gain field from a grid x grid lattice of N(0, sigma) values.
class TintField {
 public:
  TintField(const PriorSimOptions& o, int view, int k) : n_(std::max(o.tint_grid, 2)) {
    Pcg32 rng(mix_seed(o.seed, mix_seed(uint64_t(view), uint64_t(k), kTint)));
    values_.resize(size_t(n_) * n_ * 3);
    for (float& v : values_) v = o.tint_sigma * rng.normal();
  }
  Vec3f at(float fx, float fy) const {  // fx, fy in [0, 1]
    float gx = fx * float(n_ - 1), gy = fy * float(n_ - 1);
    int ix = std::min(int(gx), n_ - 2), iy = std::min(int(gy), n_ - 2);
    float tx = gx - float(ix), ty = gy - float(iy);
    tx = tx * tx * (3 - 2 * tx);
    ty = ty * ty * (3 - 2 * ty);
    Vec3f out;
    for (int c = 0; c < 3; ++c) {
      auto v = [&](int x, int y) { return values_[(size_t(y) * n_ + x) * 3 + c]; };
      float a = v(ix, iy) + (v(ix + 1, iy) - v(ix, iy)) * tx;
      float b = v(ix, iy + 1) + (v(ix + 1, iy + 1) - v(ix, iy + 1)) * tx;
      out[c] = std::exp(a + (b - a) * ty);
    }
    return out;
  }

 private:
  int n_;
  std::vector<float> values_;
};

}  // namespace

Image shading_from_hdr(const Image& hdr, const Image& albedo, const std::vector<uint8_t>* exclude,
                       const std::vector<int32_t>* object_index, int radius) {
  if (!hdr.same_size(albedo)) throw std::invalid_argument("shading_from_hdr: HDR and albedo sizes differ");
  Image s(hdr.width, hdr.height, 1, 1.0f);
  std::vector<float> valid;
  for (int y = 0; y < hdr.height; ++y)
    for (int x = 0; x < hdr.width; ++x) {
      size_t i = size_t(y) * hdr.width + x;
      if (exclude && (*exclude)[i]) continue;
      float a = std::max(luminance(rgb_at(albedo, x, y)), 0.02f);
      float v = luminance(rgb_at(hdr, x, y)) / a;
      s.data[i] = std::isfinite(v) ? v : 1.0f;
      valid.push_back(s.data[i]);
    }
  float median = 1.0f;
  if (!valid.empty()) {
    auto mid = valid.begin() + valid.size() / 2;
    std::nth_element(valid.begin(), mid, valid.end());
    median = std::max(*mid, 1e-6f);
  }
  for (size_t i = 0; i < s.data.size(); ++i) {
    if (exclude && (*exclude)[i]) continue;
    s.data[i] = std::clamp(s.data[i] / median, 0.05f, 4.0f);
  }
  if (!object_index || radius <= 0) return s;
  if (object_index->size() != s.pixels()) throw std::invalid_argument("shading_from_hdr: object ids size differs");
  const auto& ids = *object_index;
  Image out = s;
  const int W = s.width, H = s.height;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      size_t i = size_t(y) * W + x;
      if (exclude && (*exclude)[i]) continue;
      double sum = 0;
      int n = 0;
      for (int yy = std::max(0, y - radius); yy <= std::min(H - 1, y + radius); ++yy)
        for (int xx = std::max(0, x - radius); xx <= std::min(W - 1, x + radius); ++xx) {
          size_t j = size_t(yy) * W + xx;
          if (ids[j] != ids[i] || (exclude && (*exclude)[j])) continue;
          sum += s.data[j];
          ++n;
        }
      out.data[i] = float(sum / n);
    }
  return out;
}

std::vector<PriorCandidate> simulate_priors(const PriorViewInput& in, const PriorSimOptions& o) {
  if (!in.albedo || !in.roughness || !in.metallic || !in.object_index)
    throw std::invalid_argument("simulate_priors: albedo, roughness, metallic and object ids are required");
  const Image& albedo = *in.albedo;
  const int W = albedo.width, H = albedo.height;
  const size_t n = albedo.pixels();
  if (albedo.channels < 3 || !in.roughness->same_size(albedo) || !in.metallic->same_size(albedo) ||
      in.object_index->size() != n || (in.shading && !in.shading->same_size(albedo)))
    throw std::invalid_argument("simulate_priors: inputs of one view must share one resolution");
  if (o.K < 1) throw std::invalid_argument("simulate_priors: K must be >= 1");

  const auto& ids = *in.object_index;
  std::vector<int32_t> objects(ids.begin(), ids.end());
  std::sort(objects.begin(), objects.end());
  objects.erase(std::unique(objects.begin(), objects.end()), objects.end());

  std::vector<PriorCandidate> out(size_t(o.K));
  for (int k = 0; k < o.K; ++k) {
    std::map<int32_t, ObjectError> err;
    for (int32_t obj : objects) err[obj] = draw_object_error(o, in.view_index, k, obj);

    Pcg32 shade_rng(mix_seed(o.seed, mix_seed(uint64_t(in.view_index), uint64_t(k), kShading)));
    const float gamma = o.shading_max * shade_rng.uniform();
    TintField tint(o, in.view_index, k);
    Pcg32 noise(mix_seed(o.seed, mix_seed(uint64_t(in.view_index), uint64_t(k), kNoise)));

    // Pass 1: per-object colour error and the outlier replacements (which need object means).
    Image a(W, H, 3);
    std::map<int32_t, std::pair<Vec3f, double>> sums;
    for (size_t i = 0; i < n; ++i) {
      int x = int(i % size_t(W)), y = int(i / size_t(W));
      Vec3f c = rgb_at(albedo, x, y);
      if (ids[i] >= 0) {
        const ObjectError& e = err[ids[i]];
        c = c * e.gain + e.offset;
        if (e.outlier == Outlier::WrongHue) c = rotate_hue(c, e.hue_angle);
        auto& s = sums[ids[i]];
        s.first += c;
        s.second += 1;
      }
      set_rgb(a, x, y, c);
    }
    for (size_t i = 0; i < n; ++i) {
      if (ids[i] < 0) continue;
      const ObjectError& e = err[ids[i]];
      int x = int(i % size_t(W)), y = int(i / size_t(W));
      if (e.outlier == Outlier::Flat) set_rgb(a, x, y, e.flat_colour);
      if (e.outlier == Outlier::MissingPattern) {
        const auto& s = sums[ids[i]];
        set_rgb(a, x, y, s.first / float(s.second));
      }
    }

    // Pass 2: image-space effects, then quantisation.
    PriorCandidate& cand = out[size_t(k)];
    cand.albedo = ImageU8(W, H, 3);
    cand.roughness = ImageU8(W, H, 1);
    cand.metallic = ImageU8(W, H, 1);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        size_t i = size_t(y) * W + x;
        Vec3f c = rgb_at(a, x, y);
        if (in.shading && gamma > 0) c *= std::pow(in.shading->data[i], gamma);
        if (o.tint_sigma > 0)
          c *= tint.at(W > 1 ? float(x) / float(W - 1) : 0.5f, H > 1 ? float(y) / float(H - 1) : 0.5f);
        Vec3f eps{noise.normal(), noise.normal(), noise.normal()};
        float er = noise.normal(), em = noise.normal();
        c += eps * o.noise_sigma;
        for (int ch = 0; ch < 3; ++ch) cand.albedo.at(x, y, ch) = quantize8(c[ch]);

        float r = in.roughness->data[i], m = in.metallic->data[i];
        if (ids[i] >= 0) {
          const ObjectError& e = err[ids[i]];
          r = r * e.rough_gain + e.rough_bias;
          m = m + e.metal_bias;
          if (e.metal_flip) m = 1 - m;
        }
        cand.roughness.at(x, y) = quantize8(r + o.rough_noise_sigma * er);
        cand.metallic.at(x, y) = quantize8(m + o.metal_noise_sigma * em);
      }
  }
  return out;
}

}  // namespace iif::synth
