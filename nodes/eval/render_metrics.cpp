#include "eval/render_metrics.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "core/image_io.h"
#include "eval/material_metrics.h"

namespace iif {

void EmissionScoreSums::add(const Image& p, const Image& t) {
  if (!p.same_size(t) || p.channels < 1 || t.channels < 1)
    throw std::invalid_argument("emission_scores: view " + std::to_string(views_) + " has mismatched image sizes");
  const int pc = std::min(p.channels, 3), tc = std::min(t.channels, 3);
  const int channels = std::max(pc, tc);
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
        sq_ += d * d;
        ++count_;
      }
      bool pe = pmax > threshold_, te = tmax > threshold_;
      inter_ += (pe && te) ? 1 : 0;
      uni_ += (pe || te) ? 1 : 0;
    }
  ++views_;
}

EmissionScores EmissionScoreSums::scores() const {
  EmissionScores s;
  s.intersection = inter_;
  s.uni = uni_;
  s.iou = uni_ > 0 ? inter_ / uni_ : 1.0;
  s.log_l2 = count_ ? sq_ / double(count_) : 0.0;
  return s;
}

EmissionScores emission_scores(const std::vector<Image>& pred, const std::vector<Image>& truth, float threshold) {
  if (pred.size() != truth.size())
    throw std::invalid_argument("emission_scores: " + std::to_string(pred.size()) + " predicted views vs " +
                                std::to_string(truth.size()) + " true views");
  EmissionScoreSums sums(threshold);
  for (size_t v = 0; v < pred.size(); ++v) sums.add(pred[v], truth[v]);
  return sums.scores();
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

std::vector<size_t> rerender_views(size_t views, size_t stride, size_t max_views) {
  return rerender_views({}, views, stride, max_views);
}

std::vector<size_t> rerender_views(const std::vector<uint8_t>& enabled, size_t views, size_t stride, size_t max_views) {
  if (stride == 0 || max_views == 0) throw std::invalid_argument("rerender_views: stride and max_views must be >= 1");
  if (!enabled.empty() && enabled.size() != views)
    throw std::invalid_argument("rerender_views: " + std::to_string(enabled.size()) + " flags for " +
                                std::to_string(views) + " views");
  std::vector<size_t> strided;  // every stride-th view, the disabled ones left out
  for (size_t v = 0; v < views; v += stride)
    if (enabled.empty() || enabled[v]) strided.push_back(v);
  if (strided.size() <= max_views) return strided;
  std::vector<size_t> out;
  for (size_t i = 0; i < max_views; ++i) out.push_back(strided[i * strided.size() / max_views]);
  return out;
}

ImageScores score_render_parts(const std::vector<Image>& parts, const std::function<Image(const Image&)>& compared,
                               const Image& truth) {
  if (parts.size() == 1) return score(compared(parts[0]), truth);
  if (parts.size() == 2) return score_debiased(compared(parts[0]), compared(parts[1]), truth);
  if (parts.size() != 4)
    throw std::invalid_argument("score_render_parts: " + std::to_string(parts.size()) +
                                " parts (expected 1, 2 or 4 independent renders)");
  // Each half: the jackknife of its mean and its two quarters (equal sample counts, so the
  // half is their plain mean); the two halves are independent, so their product scores the limit.
  auto half = [&](size_t k) {
    const Image& p = parts[k];
    const Image& q = parts[k + 1];
    if (!p.same_size(q)) throw std::invalid_argument("score_render_parts: parts of different sizes");
    Image mean = p;
    for (size_t i = 0; i < mean.data.size(); ++i) mean.data[i] = 0.5f * (p.data[i] + q.data[i]);
    return jackknife_corrected(compared(mean), compared(p), compared(q));
  };
  return score_debiased_estimates(half(0), half(2), truth);
}

}  // namespace iif
