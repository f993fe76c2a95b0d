#include "render/crf.h"

#include <algorithm>
#include <limits>
#include <cmath>
#include <stdexcept>
#include <string>

namespace iif {
namespace {

std::vector<float> linear_curve(int n) {
  std::vector<float> c(n);
  for (int i = 0; i < n; ++i) c[i] = float(i) / float(n - 1);
  return c;
}

}  // namespace

Crf::Crf() {
  for (auto& c : curve_) c = linear_curve(1024);
}

Crf::Crf(const CrfTable& table) {
  size_t n = table.curve[0].size();
  if (n < 2) throw std::invalid_argument("Crf: the response table needs at least 2 samples per channel, got " + std::to_string(n));
  for (int ch = 0; ch < 3; ++ch) {
    const auto& src = table.curve[ch];
    if (src.size() != n)
      throw std::invalid_argument("Crf: channel " + std::to_string(ch) + " has " + std::to_string(src.size()) +
                                  " samples, channel 0 has " + std::to_string(n));
    auto& dst = curve_[ch];
    dst.resize(n);
    float running = -std::numeric_limits<float>::infinity();
    for (size_t i = 0; i < n; ++i) {
      if (!std::isfinite(src[i]))
        throw std::invalid_argument("Crf: channel " + std::to_string(ch) + " sample " + std::to_string(i) + " is not finite");
      running = std::max(running, src[i]);  // forces monotonicity (docs/method.md §9.1)
      dst[i] = running;
    }
  }
}

Crf Crf::gamma(float g, int samples) {
  if (!(g > 0) || samples < 2) throw std::invalid_argument("Crf::gamma: need g > 0 and at least 2 samples");
  Crf c;
  for (auto& curve : c.curve_) {
    curve.resize(samples);
    for (int i = 0; i < samples; ++i) curve[i] = std::pow(float(i) / float(samples - 1), 1.0f / g);
  }
  return c;
}

float Crf::apply(int channel, float x) const {
  const auto& c = curve_[std::clamp(channel, 0, 2)];
  if (!(x > 0)) x = 0;  // also maps NaN to 0
  if (x > 1) x = 1;
  float pos = x * float(c.size() - 1);
  size_t i = std::min(size_t(pos), c.size() - 2);
  float t = pos - float(i);
  return c[i] + (c[i + 1] - c[i]) * t;
}

float Crf::inverse(int channel, float y) const {
  const auto& c = curve_[std::clamp(channel, 0, 2)];
  const float n1 = float(c.size() - 1);
  if (!(y > c.front())) return 0.0f;  // at or below the darkest response (NaN too)
  if (y >= c.back()) {
    // Saturated: the smallest x that reaches the top, so flat tops invert consistently.
    auto it = std::lower_bound(c.begin(), c.end(), c.back());
    return float(it - c.begin()) / n1;
  }
  // First sample >= y; on a flat region that is its left end, so the answer is consistent.
  auto it = std::lower_bound(c.begin(), c.end(), y);
  size_t i = size_t(it - c.begin());  // 1 <= i <= n-1, c[i-1] < y <= c[i]
  float lo = c[i - 1], hi = c[i];
  float t = (y - lo) / (hi - lo);  // hi > lo strictly
  return (float(i - 1) + t) / n1;
}

CrfTable Crf::table() const {
  CrfTable t;
  for (int ch = 0; ch < 3; ++ch) t.curve[ch] = curve_[ch];
  return t;
}

Image synthesize_ldr(const Image& hdr, float exposure, const Crf& crf) {
  Image out(hdr.width, hdr.height, hdr.channels);
  for (size_t p = 0; p < hdr.pixels(); ++p)
    for (int c = 0; c < hdr.channels; ++c) {
      size_t i = p * hdr.channels + c;
      float v = exposure * hdr.data[i];
      if (!(v > 0)) v = 0;  // NaN and negatives are black
      if (v > 1) v = 1;
      float y = crf.apply(std::min(c, 2), v);
      out.data[i] = std::round(255.0f * y) / 255.0f;
    }
  return out;
}

float crf_table_at(const std::vector<float>& curve, float x) {
  if (curve.empty()) throw std::invalid_argument("crf_table_at: empty curve");
  if (curve.size() == 1) return curve[0];
  x = std::clamp(std::isfinite(x) ? x : 0.0f, 0.0f, 1.0f);
  float f = x * float(curve.size() - 1);
  size_t i = std::min(size_t(f), curve.size() - 2);
  float w = f - float(i);
  return curve[i] * (1 - w) + curve[i + 1] * w;
}

double crf_l2(const CrfTable& fitted, const CrfTable& truth, int samples) {
  if (fitted.empty() || truth.empty()) throw std::invalid_argument("crf_l2: a camera-response table is empty");
  if (samples < 2) samples = 2;
  double sum = 0;
  for (int c = 0; c < 3; ++c) {
    const auto& a = fitted.curve[c].empty() ? fitted.curve[0] : fitted.curve[c];
    const auto& b = truth.curve[c].empty() ? truth.curve[0] : truth.curve[c];
    for (int i = 0; i < samples; ++i) {
      float x = float(i) / float(samples - 1);
      double d = double(crf_table_at(a, x)) - double(crf_table_at(b, x));
      sum += d * d;
    }
  }
  return sum / (3.0 * samples);
}

}  // namespace iif
