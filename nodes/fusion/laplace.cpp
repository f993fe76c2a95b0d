#include "fusion/laplace.h"

#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace iif {

void softmax_weights(const float* z, int stride, int K, float tau, float* w) {
  tau = std::max(tau, 1e-6f);
  float zmax = -std::numeric_limits<float>::infinity();
  for (int k = 0; k < K; ++k)
    if (std::isfinite(z[k * stride])) zmax = std::max(zmax, z[k * stride]);
  if (!std::isfinite(zmax)) {
    for (int k = 0; k < K; ++k) w[k] = 1.0f / K;
    return;
  }
  double sum = 0;
  for (int k = 0; k < K; ++k) {
    float zk = z[k * stride];
    w[k] = std::isfinite(zk) ? std::exp((zk - zmax) / tau) : 0.0f;
    sum += w[k];
  }
  for (int k = 0; k < K; ++k) w[k] = float(w[k] / sum);  // sum >= 1 (the max term)
}

float lower_median(float* v, int n) {
  const int m = (n - 1) / 2;
  std::nth_element(v, v + m, v + n);
  return v[m];
}

void laplace_reference(const float* x, const float* w, int K, float* mu, float* b, float* scratch) {
  static constexpr int kGroupOf[kCandidateChannels] = {0, 0, 0, 1, 2};
  for (int c = 0; c < kCandidateChannels; ++c) {
    const int g = kGroupOf[c];
    double m = 0;
    for (int k = 0; k < K; ++k) m += double(w[k * 3 + g]) * x[k * kCandidateChannels + c];
    mu[c] = float(m);
    for (int k = 0; k < K; ++k) scratch[k] = std::fabs(x[k * kCandidateChannels + c] - mu[c]);
    b[c] = std::max(lower_median(scratch, K), kLaplaceScaleFloor);
  }
}

void transformed_candidates(const Candidates& c, const Alignment& a, size_t view, int x, int y, int segment,
                            float* out) {
  for (int k = 0; k < c.K; ++k) {
    const uint8_t* p = c.pixel(view, k, x, y);
    Vec3f al = apply_albedo_transform(a.albedo_at(segment, k),
                                      {Candidates::decode(p[0]), Candidates::decode(p[1]), Candidates::decode(p[2])});
    float* o = out + k * kCandidateChannels;
    o[0] = al.x;
    o[1] = al.y;
    o[2] = al.z;
    o[3] = apply_roughness_transform(a.roughness_at(segment, k), Candidates::decode(p[3]));
    o[4] = apply_metallic_transform(a.metallic_at(segment, k), Candidates::decode(p[4]));
  }
}

MaterialMaps laplace_reference_maps(const Candidates& c, const Segments& s, const Alignment& a, float temperature) {
  if (c.views.size() != s.pixel_segment.size())
    throw std::invalid_argument("laplace_reference_maps: " + std::to_string(c.views.size()) + " candidate views but " +
                                std::to_string(s.pixel_segment.size()) + " segment views");
  if (a.S != int(s.size()) || a.K != c.K)
    throw std::invalid_argument("laplace_reference_maps: alignment is " + std::to_string(a.S) + " x " +
                                std::to_string(a.K) + ", expected " + std::to_string(s.size()) + " segments x " +
                                std::to_string(c.K) + " candidates");
  MaterialMaps maps;
  const int K = c.K;
  for (size_t v = 0; v < c.views.size(); ++v) {
    const int W = c.views[v].width, H = c.views[v].height;
    if (s.pixel_segment[v].size() != size_t(W) * H)
      throw std::invalid_argument("laplace_reference_maps: view " + std::to_string(v) +
                                  " segment map does not match the candidate resolution");
    maps.views.push_back(ViewMaps::zeros(W, H));
    ViewMaps& out = maps.views.back();
    tbb::parallel_for(tbb::blocked_range<int>(0, H), [&](const tbb::blocked_range<int>& rows) {
      std::vector<float> x(size_t(K) * kCandidateChannels), w(size_t(K) * 3), wg(K), scratch(K);
      float mu[kCandidateChannels], b[kCandidateChannels];
      for (int y = rows.begin(); y < rows.end(); ++y)
        for (int px = 0; px < W; ++px) {
          const int seg = s.pixel_segment[v][size_t(y) * W + px];
          if (seg < 0) continue;
          transformed_candidates(c, a, v, px, y, seg, x.data());
          const float* z = a.logits_at(seg, 0);
          for (int g = 0; g < 3; ++g) {
            softmax_weights(z + g, 3, K, temperature, wg.data());
            for (int k = 0; k < K; ++k) w[size_t(k) * 3 + g] = wg[k];
          }
          laplace_reference(x.data(), w.data(), K, mu, b, scratch.data());
          for (int ch = 0; ch < 3; ++ch) {
            out.albedo.at(px, y, ch) = mu[ch];
            out.albedo_scale.at(px, y, ch) = b[ch];
          }
          out.roughness.at(px, y) = mu[3];
          out.roughness_scale.at(px, y) = b[3];
          out.metallic.at(px, y) = mu[4];
          out.metallic_scale.at(px, y) = b[4];
        }
    });
  }
  return maps;
}

}  // namespace iif
