#include "fusion/alignment_init.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <tbb/parallel_for.h>

namespace iif {
namespace {

constexpr int C5 = kCandidateChannels;

double lower_median_d(std::vector<double>& v) {
  if (v.empty()) return 0;
  const size_t m = (v.size() - 1) / 2;
  std::nth_element(v.begin(), v.begin() + m, v.end());
  return v[m];
}

// Segment ranges per view: segments are stored view-major (build_segments), but do not rely on
// it — collect the ids per view.
std::vector<std::vector<int>> segments_of_views(const Segments& s, size_t views) {
  std::vector<std::vector<int>> out(views);
  for (size_t i = 0; i < s.size(); ++i) {
    const int v = s.segments[i].view;
    if (v < 0 || size_t(v) >= views) throw std::invalid_argument("segment " + std::to_string(i) + " names view " +
                                                                 std::to_string(v) + " out of range");
    out[v].push_back(int(i));
  }
  return out;
}

void check_shapes(const Candidates& c, const Segments& s) { check_segment_maps(c, s, "alignment init"); }

}  // namespace

std::vector<double> segment_candidate_means(const Candidates& c, const Segments& s) {
  check_shapes(c, s);
  const int K = c.K;
  std::vector<double> sums(s.size() * K * C5, 0.0);
  std::vector<int64_t> counts(s.size(), 0);
  tbb::parallel_for(size_t(0), c.views.size(), [&](size_t v) {  // a segment lives in one view: no races
    const int W = c.views[v].width;
    const auto& ps = s.pixel_segment[v];
    for (size_t p = 0; p < ps.size(); ++p) {
      const int seg = ps[p];
      if (seg < 0) continue;
      ++counts[seg];
      for (int k = 0; k < K; ++k) {
        const uint8_t* px = c.pixel(v, k, int(p % W), int(p / W));
        double* acc = &sums[(size_t(seg) * K + k) * C5];
        for (int ch = 0; ch < C5; ++ch) acc[ch] += Candidates::decode(px[ch]);
      }
    }
  });
  for (size_t seg = 0; seg < s.size(); ++seg)
    if (counts[seg] > 0)
      for (int i = 0; i < K * C5; ++i) sums[seg * K * C5 + i] /= double(counts[seg]);
  return sums;
}

std::vector<double> object_consensus(const Segments& s, int K, const std::vector<double>& means, int num_objects) {
  std::vector<double> out(size_t(std::max(num_objects, 0)) * C5, 0.0);
  std::vector<std::vector<int>> segs_of(std::max(num_objects, 0));
  for (size_t i = 0; i < s.size(); ++i) {
    const int o = s.segments[i].object;
    if (o >= 0 && o < num_objects && s.segments[i].pixels > 0) segs_of[o].push_back(int(i));
  }
  std::vector<double> vals;
  for (int o = 0; o < num_objects; ++o)
    for (int ch = 0; ch < C5; ++ch) {
      vals.clear();
      for (int seg : segs_of[o])
        for (int k = 0; k < K; ++k) vals.push_back(means[(size_t(seg) * K + k) * C5 + ch]);
      out[size_t(o) * C5 + ch] = lower_median_d(vals);
    }
  return out;
}

bool solve_ridge(int n, const double* M, const double* b, double lambda, const double* w0, double* w) {
  double L[16] = {0}, y[4];
  for (int i = 0; i < n; ++i)
    for (int j = 0; j <= i; ++j) {
      double sum = M[i * n + j] + (i == j ? lambda : 0.0);
      for (int k = 0; k < j; ++k) sum -= L[i * 4 + k] * L[j * 4 + k];
      if (i == j) {
        if (!(sum > 1e-300) || !std::isfinite(sum)) {
          std::copy(w0, w0 + n, w);
          return false;
        }
        L[i * 4 + i] = std::sqrt(sum);
      } else {
        L[i * 4 + j] = sum / L[j * 4 + j];
      }
    }
  for (int i = 0; i < n; ++i) {  // L y = b + λ w0
    double sum = b[i] + lambda * w0[i];
    for (int k = 0; k < i; ++k) sum -= L[i * 4 + k] * y[k];
    y[i] = sum / L[i * 4 + i];
  }
  for (int i = n - 1; i >= 0; --i) {  // Lᵀ w = y
    double sum = y[i];
    for (int k = i + 1; k < n; ++k) sum -= L[k * 4 + i] * w[k];
    w[i] = sum / L[i * 4 + i];
  }
  return true;
}

Alignment consensus_alignment(const Candidates& c, const Segments& s, double ridge) {
  check_shapes(c, s);
  const int K = c.K;
  const int S = int(s.size());
  Alignment out = Alignment::identity(S, K);
  if (S == 0 || K == 0) return out;
  int num_objects = 0;
  for (const auto& seg : s.segments) num_objects = std::max(num_objects, seg.object + 1);

  const auto means = segment_candidate_means(c, s);
  const auto consensus = object_consensus(s, K, means, num_objects);
  const auto view_segs = segments_of_views(s, c.views.size());

  tbb::parallel_for(size_t(0), c.views.size(), [&](size_t v) {
    const auto& segs = view_segs[v];
    if (segs.empty()) return;
    const int W = c.views[v].width;
    const auto& ps = s.pixel_segment[v];
    // Pass 1: per-pixel median over candidates, and its segment mean.
    std::vector<float> med(ps.size() * C5, 0.0f);
    std::vector<double> med_sum(size_t(S) * C5, 0.0);  // indexed by global segment id (sparse use)
    std::vector<float> tmp(K);
    for (size_t p = 0; p < ps.size(); ++p) {
      const int seg = ps[p];
      if (seg < 0) continue;
      for (int ch = 0; ch < C5; ++ch) {
        for (int k = 0; k < K; ++k) tmp[k] = Candidates::decode(c.pixel(v, k, int(p % W), int(p / W))[ch]);
        const int m = (K - 1) / 2;
        std::nth_element(tmp.begin(), tmp.begin() + m, tmp.end());
        med[p * C5 + ch] = tmp[m];
        med_sum[size_t(seg) * C5 + ch] += tmp[m];
      }
    }
    // Pass 2: targets and normal equations per (segment, candidate).
    struct Normal {
      double XtX[16] = {0}, XtY[12] = {0};    // albedo: x = [r g b 1], y = target rgb
      double r2[4] = {0}, ry[2] = {0};        // roughness: x = [r 1]
      double m2[4] = {0}, my[2] = {0};        // metallic
    };
    std::vector<Normal> eq(segs.size() * K);
    std::vector<int> local(S, -1);
    for (size_t i = 0; i < segs.size(); ++i) local[segs[i]] = int(i);
    for (size_t p = 0; p < ps.size(); ++p) {
      const int seg = ps[p];
      if (seg < 0) continue;
      const double n = double(s.segments[seg].pixels);
      const int o = s.segments[seg].object;
      double y[C5];
      for (int ch = 0; ch < C5; ++ch) {
        const double mean = med_sum[size_t(seg) * C5 + ch] / n;
        const double target = consensus[size_t(o) * C5 + ch];
        const double x = med[p * C5 + ch];
        double t = (ch < 3 && mean > 1e-3) ? x * (target / mean) : x + (target - mean);
        y[ch] = std::clamp(t, ch == 3 ? 0.02 : 0.0, 1.0);
      }
      for (int k = 0; k < K; ++k) {
        const uint8_t* px = c.pixel(v, k, int(p % W), int(p / W));
        const double x[4] = {Candidates::decode(px[0]), Candidates::decode(px[1]), Candidates::decode(px[2]), 1.0};
        Normal& e = eq[size_t(local[seg]) * K + k];
        for (int i = 0; i < 4; ++i) {
          for (int j = 0; j < 4; ++j) e.XtX[i * 4 + j] += x[i] * x[j];
          for (int r = 0; r < 3; ++r) e.XtY[i * 3 + r] += x[i] * y[r];
        }
        const double r = Candidates::decode(px[3]), m = Candidates::decode(px[4]);
        e.r2[0] += r * r, e.r2[1] += r, e.r2[2] += r, e.r2[3] += 1, e.ry[0] += r * y[3], e.ry[1] += y[3];
        e.m2[0] += m * m, e.m2[1] += m, e.m2[2] += m, e.m2[3] += 1, e.my[0] += m * y[4], e.my[1] += y[4];
      }
    }
    for (size_t i = 0; i < segs.size(); ++i) {
      const int seg = segs[i];
      const double lambda = ridge * double(std::max<int64_t>(s.segments[seg].pixels, 1));
      for (int k = 0; k < K; ++k) {
        const Normal& e = eq[i * K + k];
        float* T = out.albedo_at(seg, k);
        for (int r = 0; r < 3; ++r) {
          double b[4], w0[4] = {0, 0, 0, 0}, w[4];
          w0[r] = 1.0;
          for (int j = 0; j < 4; ++j) b[j] = e.XtY[j * 3 + r];
          solve_ridge(4, e.XtX, b, lambda, w0, w);
          for (int j = 0; j < 4; ++j) T[r * 4 + j] = float(w[j]);
        }
        const double id2[2] = {1.0, 0.0};
        double w2[2];
        solve_ridge(2, e.r2, e.ry, lambda, id2, w2);
        out.roughness_at(seg, k)[0] = float(w2[0]), out.roughness_at(seg, k)[1] = float(w2[1]);
        solve_ridge(2, e.m2, e.my, lambda, id2, w2);
        out.metallic_at(seg, k)[0] = float(w2[0]), out.metallic_at(seg, k)[1] = float(w2[1]);
      }
    }
  });
  return out;
}

}  // namespace iif
