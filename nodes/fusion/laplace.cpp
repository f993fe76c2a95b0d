#include "fusion/laplace.h"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace iif {

void transformed_candidates(const Candidates& c, const Alignment& a, size_t view, int x, int y, int segment,
                            float* out) {
  // Chunks of kMaxCandidates keep the decode buffers on the stack for any K; each candidate is
  // transformed on its own, so chunking changes nothing.
  float cand[kMaxCandidates * kChannels];
  uint8_t pass[kMaxCandidates * kChannels];
  for (int k0 = 0; k0 < c.K; k0 += kMaxCandidates) {
    const int n = std::min(kMaxCandidates, c.K - k0);
    for (int k = 0; k < n; ++k) {
      const uint8_t* p = c.pixel(view, k0 + k, x, y);
      for (int ch = 0; ch < kChannels; ++ch) cand[k * kChannels + ch] = Candidates::decode(p[ch]);
    }
    transform_candidates(cand, n, a.albedo_at(segment, k0), a.roughness_at(segment, k0), a.metallic_at(segment, k0),
                         out + size_t(k0) * kChannels, pass);
  }
}

MaterialMaps laplace_reference_maps(const Candidates& c, const Segments& s, const Alignment& a, float temperature) {
  check_segment_maps(c, s, "laplace_reference_maps");
  if (a.S != int(s.size()) || a.K != c.K)
    throw std::invalid_argument("laplace_reference_maps: alignment is " + std::to_string(a.S) + " x " +
                                std::to_string(a.K) + ", expected " + std::to_string(s.size()) + " segments x " +
                                std::to_string(c.K) + " candidates");
  MaterialMaps maps;
  const int K = c.K;
  for (size_t v = 0; v < c.views.size(); ++v) {
    const int W = c.views[v].width, H = c.views[v].height;
    maps.views.push_back(ViewMaps::zeros(W, H));
    ViewMaps& out = maps.views.back();
    tbb::parallel_for(tbb::blocked_range<int>(0, H), [&](const tbb::blocked_range<int>& rows) {
      std::vector<float> x(size_t(K) * kChannels), w(size_t(K) * kGroups);
      std::vector<std::pair<float, int>> dev(K);
      ReferenceLaplace ref;
      for (int y = rows.begin(); y < rows.end(); ++y)
        for (int px = 0; px < W; ++px) {
          const int seg = s.pixel_segment[v][size_t(y) * W + px];
          if (seg < 0) continue;
          transformed_candidates(c, a, v, px, y, seg, x.data());
          reference_forward(x.data(), a.logits_at(seg, 0), K, temperature, w.data(), ref, dev.data());
          for (int ch = 0; ch < 3; ++ch) {
            out.albedo.at(px, y, ch) = ref.mu[ch];
            out.albedo_scale.at(px, y, ch) = ref.b[ch];
          }
          out.roughness.at(px, y) = ref.mu[3];
          out.roughness_scale.at(px, y) = ref.b[3];
          out.metallic.at(px, y) = ref.mu[4];
          out.metallic_scale.at(px, y) = ref.b[4];
        }
    });
  }
  return maps;
}

}  // namespace iif
