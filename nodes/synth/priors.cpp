#include "synth/priors.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

#include "core/image_io.h"
#include "core/rng.h"
#include "synth/prior_hard.h"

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
  o.view_scale_sigma = o.view_channel_sigma = 0;
  o.view_shading_max = 0;
  o.highlight_bake = 0;
  o.detail_sigma = o.warp_px = 0;
  o.view_tint_sigma = 0;
  o.view_sample_jitter = 0;
  return o;
}

PriorSimOptions PriorSimOptions::per_sample_defaults() {
  PriorSimOptions o;
  o.scale_sigma = 0.5f;
  o.channel_sigma = 0.10f;
  o.shading_max = 0.5f;
  o.tint_sigma = 0.1f;
  o.view_shading_max = o.view_scale_sigma = o.view_channel_sigma = 0;
  o.highlight_bake = o.detail_sigma = o.warp_px = o.view_tint_sigma = o.view_sample_jitter = 0;
  o.detail_period = 6.0f;
  return o;
}

const char* const PriorSimOptions::kDifficulties[3] = {"easy", "medium", "hard"};

// Values: calibrated on the demo scene (seed 0) with bench/synth/prior_ladder.sh so that one
// candidate after the per-object affine fit loses ~3 dB (medium) and ~5.5 dB (hard) against
// easy while the raw PSNR stays within ~0.4 dB of the paper's 13.1 (docs/synthetic-data.md).
PriorSimOptions PriorSimOptions::preset(const std::string& difficulty) {
  PriorSimOptions o;
  if (difficulty == "easy") return o;
  if (difficulty == "medium") {
    o.material_scale_sigma = 0.1f;
    o.material_channel_sigma = 0.08f;
    o.colour_shading = 0.7f;
    o.bleed_px = 1;
    o.tone_sigma = 0.4f;
    o.lowfreq_sigma = 0.1f;
    o.gloss_metal_confusion = 0.2f;
    return o;
  }
  if (difficulty == "hard") {
    o.material_scale_sigma = 0.15f;
    o.material_channel_sigma = 0.12f;
    o.colour_shading = 1.5f;
    o.bleed_px = 3;
    o.tone_sigma = 0.5f;
    o.lowfreq_sigma = 0.25f;
    o.gloss_metal_confusion = 0.4f;
    // The affine-absorbable gains give way to the errors above, so the raw PSNR stays ~13 dB.
    o.scale_sigma = 0.2f;
    o.view_scale_sigma = 0.3f;
    return o;
  }
  throw std::invalid_argument("prior difficulty '" + difficulty + "': expected easy, medium or hard");
}

std::vector<PriorOptionField> prior_option_fields(PriorSimOptions& o) {
  return {
      {"scale_sigma", &o.scale_sigma, nullptr, "std of the log overall gain per (view, object, sample)"},
      {"channel_sigma", &o.channel_sigma, nullptr, "std of the per-channel log gains per (view, object, sample)"},
      {"offset_sigma", &o.offset_sigma, nullptr, "std of the additive per-channel offset"},
      {"shading_max", &o.shading_max, nullptr, "baked shading exponent gamma ~ U(0, max) per (view, sample)"},
      {"tint_sigma", &o.tint_sigma, nullptr, "std of the low-frequency log tint per (view, sample)"},
      {"tint_grid", nullptr, &o.tint_grid, "control points per image side of the tint"},
      {"noise_sigma", &o.noise_sigma, nullptr, "per-pixel Gaussian noise std"},
      {"outlier_prob", &o.outlier_prob, nullptr, "probability of an outlier per (view, object, sample)"},
      {"rough_scale_sigma", &o.rough_scale_sigma, nullptr, "std of the log roughness gain"},
      {"rough_bias_sigma", &o.rough_bias_sigma, nullptr, "std of the roughness bias"},
      {"rough_noise_sigma", &o.rough_noise_sigma, nullptr, "per-pixel roughness noise std"},
      {"metal_bias_sigma", &o.metal_bias_sigma, nullptr, "std of the metallic bias"},
      {"metal_noise_sigma", &o.metal_noise_sigma, nullptr, "per-pixel metallic noise std"},
      {"metal_flip_prob", &o.metal_flip_prob, nullptr, "probability that an object's metallic flips"},
      {"view_shading_max", &o.view_shading_max, nullptr,
       "per-view baked shading exponent gamma_v ~ U(0, max), shared by the view's samples"},
      {"view_scale_sigma", &o.view_scale_sigma, nullptr,
       "std of the log overall gain per (view, object), shared by the view's samples"},
      {"view_channel_sigma", &o.view_channel_sigma, nullptr,
       "std of the per-channel log gains per (view, object), shared by the view's samples"},
      {"highlight_bake", &o.highlight_bake, nullptr,
       "fraction of the view's highlights (shading above its local object mean, glossy surfaces) baked into albedo"},
      {"highlight_roughness", &o.highlight_roughness, nullptr, "roughness at which the highlight weight reaches 0"},
      {"highlight_radius", nullptr, &o.highlight_radius, "box radius in pixels of the local shading mean"},
      {"detail_sigma", &o.detail_sigma, nullptr, "std of the log gain of the per-view image-space detail pattern"},
      {"detail_period", &o.detail_period, nullptr, "feature size of the detail pattern in pixels"},
      {"warp_px", &o.warp_px, nullptr, "std of the per-view texture displacement in pixels"},
      {"warp_period", &o.warp_period, nullptr, "feature size of the displacement field in pixels"},
      {"view_tint_sigma", &o.view_tint_sigma, nullptr, "std of the per-view log tint, shared by the view's samples"},
      {"view_tint_grid", nullptr, &o.view_tint_grid, "control points per image side of the per-view tint"},
      {"view_sample_jitter", &o.view_sample_jitter, nullptr,
       "relative per-sample perturbation of every view-level effect"},
      {"view_faithful_prob", &o.view_faithful_prob, nullptr,
       "per (view, object, sample): probability that the sample is free of the view-level effects (multi-modal samples)"},
      {"material_scale_sigma", &o.material_scale_sigma, nullptr,
       "std of the log overall gain per object, shared by every view and sample (systematic bias)"},
      {"material_channel_sigma", &o.material_channel_sigma, nullptr,
       "std of the per-channel log gains per object, shared by every view and sample"},
      {"colour_shading", &o.colour_shading, nullptr,
       "exponent (x U(0.5, 1.5) per view) of the HDR's chromaticity relative to the albedo baked into albedo"},
      {"bleed_px", nullptr, &o.bleed_px, "radius (px) of the band along object boundaries blurred across objects"},
      {"tone_sigma", &o.tone_sigma, nullptr, "std of the per-(view, object) log gamma and S-curve of the tone curve"},
      {"lowfreq_sigma", &o.lowfreq_sigma, nullptr, "std of the log gain of the per-view coloured low-frequency field"},
      {"lowfreq_period", &o.lowfreq_period, nullptr, "feature size (px) of the low-frequency field"},
      {"gloss_metal_confusion", &o.gloss_metal_confusion, nullptr,
       "per (view, object): probability that a glossy dielectric is read as metal, or a metal as dielectric"},
  };
}

PriorSimOptions rung_with_overrides(PriorSimOptions rung, PriorSimOptions asked) {
  PriorSimOptions easy;
  const std::vector<PriorOptionField> defaults = prior_option_fields(easy);
  const std::vector<PriorOptionField> wanted = prior_option_fields(asked);
  const std::vector<PriorOptionField> fields = prior_option_fields(rung);
  for (size_t f = 0; f < fields.size(); ++f) {
    if (fields[f].f) {
      if (*wanted[f].f != *defaults[f].f) *fields[f].f = *wanted[f].f;
    } else {
      if (*wanted[f].i != *defaults[f].i) *fields[f].i = *wanted[f].i;
    }
  }
  return rung;
}

bool set_prior_option(PriorSimOptions& o, const std::string& name, const std::string& value) {
  for (const PriorOptionField& f : prior_option_fields(o)) {
    if (name != f.name) continue;
    size_t used = 0;
    try {
      if (f.f) *f.f = std::stof(value, &used);
      else *f.i = std::stoi(value, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != value.size())
      throw std::invalid_argument("prior option " + name + ": expected a number, got '" + value + "'");
    return true;
  }
  return false;
}

namespace {

// Random-stream tags, so that switching one effect on or off never changes another's draws.
enum Stream : uint64_t {
  kObject = 1,
  kTint = 2,
  kNoise = 3,
  kShading = 4,
  // view-level streams: seeded without the sample index, so every sample of a view shares them
  kViewObject = 5,
  kViewDetail = 6,
  kViewWarp = 7,
  kViewTint = 8,
  kViewHighlight = 9,
  // per-sample perturbations of the view-level effects
  kSampleDetail = 10,
  kSampleWarp = 11,
  kSampleTint = 12,
  kSampleJitter = 13,
  kViewShading = 14,
};

enum class Outlier { None, Flat, WrongHue, MissingPattern };

struct ObjectError {
  Vec3f gain{1.0f}, offset{0.0f};
  Outlier outlier = Outlier::None;
  Vec3f flat_colour{0.5f};
  float hue_angle = 0;
  float rough_gain = 1, rough_bias = 0, metal_bias = 0;
  bool metal_flip = false;
  float view_jitter[4] = {0, 0, 0, 0};  // N(0, 1): this sample's perturbation of the view gain
  bool faithful = false;                 // free of the view-level image effects (view_faithful_prob)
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
  for (float& j : e.view_jitter) j = rng.normal();  // appended: earlier draws are unchanged
  e.faithful = rng.uniform() < o.view_faithful_prob;  // appended likewise
  return e;
}

// Per-(view, object) log gains shared by the samples of a view: overall + per channel.
struct ViewObjectError {
  float log_gain = 0;
  Vec3f log_channel{0.0f};
};

ViewObjectError draw_view_object_error(const PriorSimOptions& o, int view, int32_t object) {
  Pcg32 rng(mix_seed(o.seed, mix_seed(uint64_t(view), kViewObject), uint64_t(object + 1)));
  ViewObjectError e;
  e.log_gain = o.view_scale_sigma * rng.normal();
  for (int c = 0; c < 3; ++c) e.log_channel[c] = o.view_channel_sigma * rng.normal();
  return e;
}

// Band-limited noise in image coordinates: N(0, 1) values on a lattice of `period` pixels,
// smoothstep-bilinear in between (so features are about `period` pixels wide and C1).
class LatticeNoise {
 public:
  LatticeNoise() = default;
  LatticeNoise(uint64_t seed, int W, int H, float period) : period_(std::max(period, 1.0f)) {
    nx_ = int(std::ceil(float(W) / period_)) + 2;
    ny_ = int(std::ceil(float(H) / period_)) + 2;
    Pcg32 rng(seed);
    values_.resize(size_t(nx_) * ny_);
    for (float& v : values_) v = rng.normal();
  }
  float at(float x, float y) const {
    if (values_.empty()) return 0;
    float gx = std::clamp(x / period_, 0.0f, float(nx_ - 1) - 1e-3f);
    float gy = std::clamp(y / period_, 0.0f, float(ny_ - 1) - 1e-3f);
    int ix = int(gx), iy = int(gy);
    float tx = gx - float(ix), ty = gy - float(iy);
    tx = tx * tx * (3 - 2 * tx);
    ty = ty * ty * (3 - 2 * ty);
    auto v = [&](int xx, int yy) { return values_[size_t(yy) * nx_ + xx]; };
    float a = v(ix, iy) + (v(ix + 1, iy) - v(ix, iy)) * tx;
    float b = v(ix, iy + 1) + (v(ix + 1, iy + 1) - v(ix, iy + 1)) * tx;
    return a + (b - a) * ty;
  }

 private:
  float period_ = 1;
  int nx_ = 0, ny_ = 0;
  std::vector<float> values_;
};

// Two octaves (period p and p/2), scaled to unit variance (a smoothstep-bilinear lattice of
// unit normals has variance ~0.44 on average over a cell; two octaves 0.44 * 1.25).
class DetailNoise {
 public:
  DetailNoise(uint64_t seed, int W, int H, float period)
      : coarse_(mix_seed(seed, 1), W, H, period), fine_(mix_seed(seed, 2), W, H, 0.5f * period) {}
  float at(float x, float y) const { return (coarse_.at(x, y) + 0.5f * fine_.at(x, y)) * 1.35f; }

 private:
  LatticeNoise coarse_, fine_;
};

// Local per-object mean of the shading (box of radius r, same object only), the smooth
// "diffuse" reference above which a pixel counts as a highlight.
std::vector<float> local_object_mean(const Image& s, const std::vector<int32_t>& ids, int r) {
  const int W = s.width, H = s.height;
  std::vector<float> out(s.data.size(), 1.0f);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      size_t i = size_t(y) * W + x;
      if (ids[i] < 0) continue;
      double sum = 0;
      int n = 0;
      for (int yy = std::max(0, y - r); yy <= std::min(H - 1, y + r); ++yy)
        for (int xx = std::max(0, x - r); xx <= std::min(W - 1, x + r); ++xx) {
          size_t j = size_t(yy) * W + xx;
          if (ids[j] != ids[i]) continue;
          sum += s.data[j];
          ++n;
        }
      out[i] = float(sum / n);
    }
  return out;
}

// The view's highlight map in albedo units per pixel (before the strength): on glossy pixels,
// how much brighter the pixel is than its local object shading, times the albedo the
// estimator would scale it by; white for dielectrics, the albedo's colour for metals.
std::vector<Vec3f> highlight_map(const PriorSimOptions& o, const PriorViewInput& in) {
  const Image& a = *in.albedo;
  const auto& ids = *in.object_index;
  std::vector<Vec3f> h(a.pixels(), Vec3f(0.0f));
  if (!in.shading || o.highlight_bake <= 0) return h;
  std::vector<float> local = local_object_mean(*in.shading, ids, std::max(o.highlight_radius, 1));
  const float r0 = std::max(o.highlight_roughness, 1e-3f);
  for (size_t i = 0; i < h.size(); ++i) {
    if (ids[i] < 0) continue;
    float gloss = std::clamp(1.0f - in.roughness->data[i] / r0, 0.0f, 1.0f);
    // Signed: a reflection of something dark darkens what the estimator reads, a highlight
    // brightens it (ratio clamped to [1/4, 4]).
    float excess = std::clamp(in.shading->data[i] / std::max(local[i], 1e-3f), 0.25f, 4.0f) - 1.0f;
    if (gloss <= 0 || excess == 0) continue;
    int x = int(i % size_t(a.width)), y = int(i / size_t(a.width));
    Vec3f c = rgb_at(a, x, y);
    float m = std::clamp(in.metallic->data[i], 0.0f, 1.0f);
    Vec3f tone = Vec3f(luminance(c)) * (1 - m) + c * m;
    h[i] = tone * (gloss * excess);
  }
  return h;
}

// Bilinear sample of `src` at (sx, sy), using only the 4 neighbours of object `id`; false when
// none of them belongs to it (the pixel keeps its own value).
bool sample_same_object(const Image& src, const std::vector<int32_t>& ids, int32_t id, float sx, float sy,
                        Vec3f& out) {
  const int W = src.width, H = src.height;
  sx = std::clamp(sx, 0.0f, float(W - 1));
  sy = std::clamp(sy, 0.0f, float(H - 1));
  int x0 = std::min(int(sx), W - 1), y0 = std::min(int(sy), H - 1);
  int x1 = std::min(x0 + 1, W - 1), y1 = std::min(y0 + 1, H - 1);
  float tx = sx - float(x0), ty = sy - float(y0);
  const int xs[4] = {x0, x1, x0, x1}, ys[4] = {y0, y0, y1, y1};
  const float ws[4] = {(1 - tx) * (1 - ty), tx * (1 - ty), (1 - tx) * ty, tx * ty};
  Vec3f sum(0.0f);
  float wsum = 0;
  for (int j = 0; j < 4; ++j) {
    if (ids[size_t(ys[j]) * W + xs[j]] != id || ws[j] <= 0) continue;
    sum += rgb_at(src, xs[j], ys[j]) * ws[j];
    wsum += ws[j];
  }
  if (wsum <= 1e-6f) return false;
  out = sum / wsum;
  return true;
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
  TintField(const PriorSimOptions& o, int view, int k)
      : TintField(mix_seed(o.seed, mix_seed(uint64_t(view), uint64_t(k), kTint)), o.tint_grid, o.tint_sigma) {}
  TintField(uint64_t seed, int grid, float sigma) : n_(std::max(grid, 2)) {
    Pcg32 rng(seed);
    values_.resize(size_t(n_) * n_ * 3);
    for (float& v : values_) v = sigma * rng.normal();
  }
  // Adds `weight` x another field's log values (the per-sample perturbation of a view tint).
  void add(const TintField& other, float weight) {
    for (size_t i = 0; i < values_.size() && i < other.values_.size(); ++i) values_[i] += weight * other.values_[i];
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
      in.object_index->size() != n || (in.shading && !in.shading->same_size(albedo)) ||
      (in.shading_chroma && (!in.shading_chroma->same_size(albedo) || in.shading_chroma->channels < 3)))
    throw std::invalid_argument("simulate_priors: inputs of one view must share one resolution");
  if (o.K < 1) throw std::invalid_argument("simulate_priors: K must be >= 1");

  const auto& ids = *in.object_index;
  std::vector<int32_t> objects(ids.begin(), ids.end());
  std::sort(objects.begin(), objects.end());
  objects.erase(std::unique(objects.begin(), objects.end()), objects.end());

  // View-level errors: drawn once per view, shared by every sample (7a-e).
  const int v = in.view_index;
  const float J = o.view_sample_jitter;
  std::map<int32_t, ViewObjectError> view_err;
  for (int32_t obj : objects) view_err[obj] = draw_view_object_error(o, v, obj);
  const bool use_highlight = o.highlight_bake > 0 && in.shading;
  const std::vector<Vec3f> highlight = highlight_map(o, in);
  const bool use_detail = o.detail_sigma > 0, use_warp = o.warp_px > 0, use_view_tint = o.view_tint_sigma > 0;
  const DetailNoise detail_view(mix_seed(o.seed, mix_seed(uint64_t(v), kViewDetail)), W, H, o.detail_period);
  const DetailNoise warp_view_x(mix_seed(o.seed, mix_seed(uint64_t(v), kViewWarp), 1), W, H, o.warp_period);
  const DetailNoise warp_view_y(mix_seed(o.seed, mix_seed(uint64_t(v), kViewWarp), 2), W, H, o.warp_period);
  const TintField view_tint(mix_seed(o.seed, mix_seed(uint64_t(v), kViewTint)), o.view_tint_grid, o.view_tint_sigma);
  Pcg32 view_shade_rng(mix_seed(o.seed, mix_seed(uint64_t(v), kViewShading)));
  const float view_gamma = o.view_shading_max * view_shade_rng.uniform();

  // Section-8 errors (synth/prior_hard.h): per material, per (view, object), per view.
  const bool use_material = o.material_scale_sigma > 0 || o.material_channel_sigma > 0;
  const bool use_tone = o.tone_sigma > 0, use_lowfreq = o.lowfreq_sigma > 0;
  const bool use_chroma = o.colour_shading > 0 && in.shading_chroma;
  std::map<int32_t, Vec3f> material_bias;
  if (use_material)
    for (int32_t obj : objects) material_bias[obj] = material_log_bias(o, obj);
  std::map<int32_t, bool> confused;
  if (o.gloss_metal_confusion > 0) {
    std::map<int32_t, std::pair<double, double>> rm;  // object: sum of roughness, metallic
    std::map<int32_t, int> count;
    for (size_t i = 0; i < n; ++i) {
      if (ids[i] < 0) continue;
      rm[ids[i]].first += in.roughness->data[i];
      rm[ids[i]].second += in.metallic->data[i];
      ++count[ids[i]];
    }
    for (const auto& [obj, sums] : rm)
      confused[obj] = confuses_gloss_and_metal(o, v, obj, float(sums.first / count[obj]),
                                               float(sums.second / count[obj]));
  }
  const float view_beta = use_chroma ? view_colour_shading(o, v) : 0.0f;
  std::vector<DetailNoise> lowfreq_view;
  if (use_lowfreq)
    for (uint64_t c = 0; c < 3; ++c)
      lowfreq_view.emplace_back(mix_seed(o.seed, mix_seed(uint64_t(v), kLowFreq), c), W, H, o.lowfreq_period);

  std::vector<PriorCandidate> out(size_t(o.K));
  for (int k = 0; k < o.K; ++k) {
    std::map<int32_t, ObjectError> err;
    for (int32_t obj : objects) {
      ObjectError e = draw_object_error(o, v, k, obj);
      const ViewObjectError& ve = view_err[obj];
      for (int c = 0; c < 3; ++c)
        e.gain[c] *= std::exp(ve.log_gain + J * o.view_scale_sigma * e.view_jitter[0] + ve.log_channel[c] +
                              J * o.view_channel_sigma * e.view_jitter[1 + c]);
      if (use_material)
        for (int c = 0; c < 3; ++c) e.gain[c] *= std::exp(material_bias[obj][c]);
      err[obj] = e;
    }
    std::map<int32_t, ToneCurve> tone;
    if (use_tone)
      for (int32_t obj : objects) tone[obj] = draw_tone_curve(o, v, k, obj);
    Pcg32 chroma_jitter(mix_seed(o.seed, mix_seed(uint64_t(v), uint64_t(k), kColourShading)));
    const float beta = view_beta * std::exp(J * chroma_jitter.normal());
    std::vector<DetailNoise> lowfreq_k;
    if (use_lowfreq && J > 0)
      for (uint64_t c = 0; c < 3; ++c)
        lowfreq_k.emplace_back(mix_seed(o.seed, mix_seed(uint64_t(v), uint64_t(k), kSampleLowFreq), c), W, H,
                               o.lowfreq_period);

    // This sample's version of the view-level image effects: the shared field plus J x its own.
    Pcg32 jitter(mix_seed(o.seed, mix_seed(uint64_t(v), uint64_t(k), kSampleJitter)));
    const float highlight_k = o.highlight_bake * std::exp(J * jitter.normal());
    const float view_gamma_k = view_gamma * std::exp(J * jitter.normal());
    const DetailNoise detail_k(mix_seed(o.seed, mix_seed(uint64_t(v), uint64_t(k), kSampleDetail)), W, H,
                               o.detail_period);
    const DetailNoise warp_kx(mix_seed(o.seed, mix_seed(uint64_t(v), uint64_t(k), kSampleWarp), 1), W, H,
                              o.warp_period);
    const DetailNoise warp_ky(mix_seed(o.seed, mix_seed(uint64_t(v), uint64_t(k), kSampleWarp), 2), W, H,
                              o.warp_period);
    TintField view_tint_k = view_tint;
    if (use_view_tint && J > 0)
      view_tint_k.add(TintField(mix_seed(o.seed, mix_seed(uint64_t(v), uint64_t(k), kSampleTint)), o.view_tint_grid,
                                o.view_tint_sigma),
                      J);

    // Pass 0: what the estimator reads off this view's image: the texture displaced by a few
    // pixels, highlights taken for albedo, hallucinated detail.
    Image base = albedo;
    if (use_warp || use_highlight || use_detail)
      for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
          size_t i = size_t(y) * W + x;
          // A faithful sample reads this object without the view's reading errors (base = truth).
          if (ids[i] < 0 || err[ids[i]].faithful) continue;
          Vec3f c = rgb_at(albedo, x, y);
          if (use_warp) {
            float fx = float(x), fy = float(y);
            float dx = o.warp_px * (warp_view_x.at(fx, fy) + J * warp_kx.at(fx, fy));
            float dy = o.warp_px * (warp_view_y.at(fx, fy) + J * warp_ky.at(fx, fy));
            Vec3f moved;
            if (sample_same_object(albedo, ids, ids[i], fx + dx, fy + dy, moved)) c = moved;
          }
          if (use_highlight) c += highlight[i] * highlight_k;
          if (use_detail)
            c *= std::exp(o.detail_sigma * (detail_view.at(float(x), float(y)) + J * detail_k.at(float(x), float(y))));
          set_rgb(base, x, y, c);
        }

    Pcg32 shade_rng(mix_seed(o.seed, mix_seed(uint64_t(v), uint64_t(k), kShading)));
    const float sample_gamma = o.shading_max * shade_rng.uniform(), gamma = sample_gamma + view_gamma_k;
    TintField tint(o, v, k);
    Pcg32 noise(mix_seed(o.seed, mix_seed(uint64_t(v), uint64_t(k), kNoise)));

    // Pass 1: per-object colour error and the outlier replacements (which need object means).
    Image a(W, H, 3);
    std::map<int32_t, std::pair<Vec3f, double>> sums;
    for (size_t i = 0; i < n; ++i) {
      int x = int(i % size_t(W)), y = int(i / size_t(W));
      Vec3f c = rgb_at(base, x, y);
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

    // Pass 2: image-space effects (the view's faithful samples skip the view-level ones), then
    // the estimator's output stage: tone curve and bleeding across boundaries.
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        size_t i = size_t(y) * W + x;
        Vec3f c = rgb_at(a, x, y);
        const bool faithful = ids[i] >= 0 && err[ids[i]].faithful;
        const float g = faithful ? sample_gamma : gamma;
        if (in.shading && g > 0) c *= std::pow(in.shading->data[i], g);
        if (use_chroma && !faithful) {
          Vec3f chroma = rgb_at(*in.shading_chroma, x, y);
          for (int ch = 0; ch < 3; ++ch) c[ch] *= std::pow(chroma[ch], beta);
        }
        const float fx = W > 1 ? float(x) / float(W - 1) : 0.5f, fy = H > 1 ? float(y) / float(H - 1) : 0.5f;
        if (o.tint_sigma > 0) c *= tint.at(fx, fy);
        if (use_view_tint && !faithful) c *= view_tint_k.at(fx, fy);
        if (use_lowfreq && !faithful)
          for (int ch = 0; ch < 3; ++ch) {
            float l = lowfreq_view[size_t(ch)].at(float(x), float(y));
            if (!lowfreq_k.empty()) l += J * lowfreq_k[size_t(ch)].at(float(x), float(y));
            c[ch] *= std::exp(o.lowfreq_sigma * l);
          }
        if (use_tone && ids[i] >= 0 && !faithful) c = tone[ids[i]].apply(c);
        set_rgb(a, x, y, c);
      }
    bleed_across_objects(a, ids, o.bleed_px);

    // Pass 3: per-pixel noise and quantisation (roughness and metallic too).
    PriorCandidate& cand = out[size_t(k)];
    cand.albedo = ImageU8(W, H, 3);
    cand.roughness = ImageU8(W, H, 1);
    cand.metallic = ImageU8(W, H, 1);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        size_t i = size_t(y) * W + x;
        Vec3f c = rgb_at(a, x, y);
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
          if (!confused.empty() && confused[ids[i]]) m = 1 - m;
        }
        cand.roughness.at(x, y) = quantize8(r + o.rough_noise_sigma * er);
        cand.metallic.at(x, y) = quantize8(m + o.metal_noise_sigma * em);
      }
  }
  return out;
}

}  // namespace iif::synth
