#include "eval/render_metrics.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "core/image_io.h"

namespace iif {

EmissionScores emission_scores(const std::vector<Image>& pred, const std::vector<Image>& truth, float threshold) {
  if (pred.size() != truth.size())
    throw std::invalid_argument("emission_scores: " + std::to_string(pred.size()) + " predicted views vs " +
                                std::to_string(truth.size()) + " true views");
  double inter = 0, uni = 0, sq = 0;
  size_t count = 0;
  for (size_t v = 0; v < pred.size(); ++v) {
    const Image& p = pred[v];
    const Image& t = truth[v];
    if (!p.same_size(t) || p.channels < 1 || t.channels < 1)
      throw std::invalid_argument("emission_scores: view " + std::to_string(v) + " has mismatched image sizes");
    int pc = std::min(p.channels, 3), tc = std::min(t.channels, 3);
    int channels = std::max(pc, tc);
    for (int y = 0; y < p.height; ++y)
      for (int x = 0; x < p.width; ++x) {
        float pmax = 0, tmax = 0;
        for (int c = 0; c < channels; ++c) {
          // A one-channel map stands for grey radiance in every channel.
          float pv = p.at(x, y, std::min(c, pc - 1));
          float tv = t.at(x, y, std::min(c, tc - 1));
          pv = std::isfinite(pv) ? std::max(pv, 0.0f) : 0.0f;
          tv = std::isfinite(tv) ? std::max(tv, 0.0f) : 0.0f;
          pmax = std::max(pmax, pv);
          tmax = std::max(tmax, tv);
          double d = std::log1p(double(pv)) - std::log1p(double(tv));
          sq += d * d;
          ++count;
        }
        bool pe = pmax > threshold, te = tmax > threshold;
        inter += (pe && te) ? 1 : 0;
        uni += (pe || te) ? 1 : 0;
      }
  }
  EmissionScores s;
  s.intersection = inter;
  s.uni = uni;
  s.iou = uni > 0 ? inter / uni : 1.0;
  s.log_l2 = count ? sq / double(count) : 0.0;
  return s;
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

Image ldr_from_radiance(const Image& radiance, float exposure, const CrfTable& crf) {
  Image out(radiance.width, radiance.height, 3);
  for (int y = 0; y < radiance.height; ++y)
    for (int x = 0; x < radiance.width; ++x) {
      Vec3f l = rgb_at(radiance, x, y);
      for (int c = 0; c < 3; ++c) {
        float v = clamp01(std::isfinite(l[c]) ? l[c] * exposure : 0.0f);
        if (!crf.empty()) v = crf_table_at(crf.curve[c].empty() ? crf.curve[0] : crf.curve[c], v);
        out.at(x, y, c) = quantize8(v) / 255.0f;
      }
    }
  return out;
}

Image hdr_for_comparison(const Image& radiance, float exposure) {
  return ldr_from_radiance(radiance, exposure, CrfTable{});
}

}  // namespace iif

namespace iif {

namespace {
void check_same(const Image& a, const Image& b, const char* what) {
  if (!a.same_size(b) || a.channels != b.channels)
    throw std::invalid_argument(std::string(what) + ": images differ in size or channels");
}
}  // namespace

double render_psnr(const Image& pred, const Image& truth) {
  check_same(pred, truth, "render_psnr");
  double se = 0;
  for (size_t i = 0; i < pred.data.size(); ++i) {
    double d = (quantize8(pred.data[i]) - quantize8(truth.data[i])) / 255.0;
    se += d * d;
  }
  double mse = se / double(std::max<size_t>(pred.data.size(), 1));
  return mse > 0 ? 10.0 * std::log10(1.0 / mse) : 100.0;  // identical images: capped at 100 dB
}

double render_ssim(const Image& pred, const Image& truth) {
  check_same(pred, truth, "render_ssim");
  const int R = 5, W = pred.width, H = pred.height;
  if (W < 2 * R + 1 || H < 2 * R + 1) throw std::invalid_argument("render_ssim: image smaller than the 11x11 window");
  double g[2 * R + 1], gs = 0;
  for (int i = -R; i <= R; ++i) gs += (g[i + R] = std::exp(-double(i * i) / (2 * 1.5 * 1.5)));
  for (double& v : g) v /= gs;
  const double C1 = 1e-4, C2 = 9e-4;
  double total = 0;
  for (int c = 0; c < pred.channels; ++c) {
    // Separable Gaussian filtering of x, y, x^2, y^2, xy (horizontal pass, then vertical).
    std::vector<double> q[5];
    for (auto& v : q) v.assign(size_t(W) * H, 0.0);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        double a = quantize8(pred.at(x, y, c)) / 255.0, b = quantize8(truth.at(x, y, c)) / 255.0;
        size_t i = size_t(y) * W + x;
        q[0][i] = a, q[1][i] = b, q[2][i] = a * a, q[3][i] = b * b, q[4][i] = a * b;
      }
    std::vector<double> tmp(size_t(W) * H);
    for (auto& v : q) {
      for (int y = 0; y < H; ++y)
        for (int x = R; x < W - R; ++x) {
          double s = 0;
          for (int k = -R; k <= R; ++k) s += g[k + R] * v[size_t(y) * W + x + k];
          tmp[size_t(y) * W + x] = s;
        }
      for (int y = R; y < H - R; ++y)
        for (int x = R; x < W - R; ++x) {
          double s = 0;
          for (int k = -R; k <= R; ++k) s += g[k + R] * tmp[size_t(y + k) * W + x];
          v[size_t(y) * W + x] = s;
        }
    }
    double sum = 0;
    for (int y = R; y < H - R; ++y)
      for (int x = R; x < W - R; ++x) {
        size_t i = size_t(y) * W + x;
        double ma = q[0][i], mb = q[1][i];
        double va = q[2][i] - ma * ma, vb = q[3][i] - mb * mb, cov = q[4][i] - ma * mb;
        sum += ((2 * ma * mb + C1) * (2 * cov + C2)) / ((ma * ma + mb * mb + C1) * (va + vb + C2));
      }
    total += sum / double((W - 2 * R) * (H - 2 * R));
  }
  return total / pred.channels;
}

}  // namespace iif
