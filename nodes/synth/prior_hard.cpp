#include "synth/prior_hard.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/rng.h"

namespace iif::synth {

Vec3f material_log_bias(const PriorSimOptions& o, int32_t object) {
  Pcg32 rng(mix_seed(o.seed, kMaterialBias, uint64_t(object + 1)));
  const float overall = o.material_scale_sigma * rng.normal();
  Vec3f b;
  for (int c = 0; c < 3; ++c) b[c] = overall + o.material_channel_sigma * rng.normal();
  return b;
}

Vec3f ToneCurve::apply(const Vec3f& c) const {
  Vec3f out;
  for (int ch = 0; ch < 3; ++ch) {
    float y = std::pow(std::clamp(c[ch], 0.0f, 1.0f), gamma[ch]);
    out[ch] = y + s[ch] * y * (1 - y) * (2 * y - 1);
  }
  return out;
}

ToneCurve draw_tone_curve(const PriorSimOptions& o, int view, int sample, int32_t object) {
  Pcg32 view_rng(mix_seed(o.seed, mix_seed(uint64_t(view), kTone), uint64_t(object + 1)));
  Pcg32 sample_rng(mix_seed(o.seed, mix_seed(uint64_t(view), uint64_t(sample), kSampleTone), uint64_t(object + 1)));
  // Shared part 0.8, per channel 0.6: unit variance per channel, correlated across channels.
  auto draw = [](Pcg32& rng, float (&v)[3]) {
    float shared = rng.normal();
    for (float& x : v) x = 0.8f * shared + 0.6f * rng.normal();
  };
  float g[3], s[3], gj[3], sj[3];
  draw(view_rng, g);
  draw(view_rng, s);
  draw(sample_rng, gj);
  draw(sample_rng, sj);
  const float sigma = o.tone_sigma, J = o.view_sample_jitter;
  ToneCurve t;
  for (int c = 0; c < 3; ++c) {
    t.gamma[c] = std::exp(sigma * (g[c] + J * gj[c]));
    t.s[c] = std::clamp(sigma * (s[c] + J * sj[c]), -0.9f, 0.9f);
  }
  return t;
}

Image shading_chroma_from_hdr(const Image& hdr, const Image& albedo, const std::vector<uint8_t>* exclude,
                              const std::vector<int32_t>* object_index, int radius) {
  if (!hdr.same_size(albedo) || hdr.channels < 3 || albedo.channels < 3)
    throw std::invalid_argument("shading_chroma_from_hdr: HDR and albedo must be RGB images of one size");
  const int W = hdr.width, H = hdr.height;
  Image s(W, H, 3, 1.0f);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      size_t i = size_t(y) * W + x;
      if (exclude && (*exclude)[i]) continue;
      Vec3f a = rgb_at(albedo, x, y), L = rgb_at(hdr, x, y), ratio;
      for (int c = 0; c < 3; ++c) ratio[c] = std::max(L[c], 0.0f) / std::max(a[c], 0.02f);
      set_rgb(s, x, y, clamped_chroma(ratio));  // black or broken pixel: neutral
    }
  if (!object_index || radius <= 0) return s;
  if (object_index->size() != s.pixels()) throw std::invalid_argument("shading_chroma_from_hdr: object ids size differs");
  const auto& ids = *object_index;
  Image out = s;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      size_t i = size_t(y) * W + x;
      if (exclude && (*exclude)[i]) continue;
      Vec3f sum(0.0f);
      int n = 0;
      for (int yy = std::max(0, y - radius); yy <= std::min(H - 1, y + radius); ++yy)
        for (int xx = std::max(0, x - radius); xx <= std::min(W - 1, x + radius); ++xx) {
          size_t j = size_t(yy) * W + xx;
          if (ids[j] != ids[i] || (exclude && (*exclude)[j])) continue;
          sum += rgb_at(s, xx, yy);
          ++n;
        }
      set_rgb(out, x, y, sum / float(n));
    }
  return out;
}

float view_colour_shading(const PriorSimOptions& o, int view) {
  Pcg32 rng(mix_seed(o.seed, mix_seed(uint64_t(view), kColourShading)));
  return o.colour_shading * (0.5f + rng.uniform());
}

void bleed_across_objects(Image& image, const std::vector<int32_t>& ids, int radius) {
  if (radius <= 0) return;
  if (ids.size() != image.pixels()) throw std::invalid_argument("bleed_across_objects: object ids size differs");
  const int W = image.width, H = image.height, C = image.channels;
  const Image src = image;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const int32_t id = ids[size_t(y) * W + x];
      bool near_boundary = false;
      std::vector<double> sum(size_t(C), 0.0);
      int n = 0;
      for (int yy = std::max(0, y - radius); yy <= std::min(H - 1, y + radius); ++yy)
        for (int xx = std::max(0, x - radius); xx <= std::min(W - 1, x + radius); ++xx) {
          size_t j = size_t(yy) * W + xx;
          near_boundary |= ids[j] != id;
          for (int c = 0; c < C; ++c) sum[size_t(c)] += src.data[j * size_t(C) + size_t(c)];
          ++n;
        }
      if (!near_boundary) continue;
      for (int c = 0; c < C; ++c)
        image.data[(size_t(y) * W + x) * size_t(C) + size_t(c)] = float(sum[size_t(c)] / n);
    }
}

bool confuses_gloss_and_metal(const PriorSimOptions& o, int view, int32_t object, float mean_roughness,
                              float mean_metallic) {
  if (o.gloss_metal_confusion <= 0) return false;
  const bool metal = mean_metallic >= 0.5f;
  const bool glossy_dielectric = !metal && mean_roughness < o.highlight_roughness;
  if (!metal && !glossy_dielectric) return false;
  Pcg32 rng(mix_seed(o.seed, mix_seed(uint64_t(view), kConfusion), uint64_t(object + 1)));
  return rng.uniform() < o.gloss_metal_confusion;
}

}  // namespace iif::synth
