// Camera response: a monotone curve per channel on [0, 1] with f(0) = 0, f(1) = 1, stored as a
// table of N samples (crf.npy is 3 x 1024), with forward, inverse and LDR synthesis.
#pragma once
#include <array>
#include <vector>

#include "core/image.h"
#include "scene/scene.h"

namespace iif {

class Crf {
 public:
  Crf();  // identity
  explicit Crf(const CrfTable& table);  // forces monotonicity (running max), throws if empty/ragged
  static Crf gamma(float g, int samples = 1024);  // f(x) = x^(1/g)
  float apply(int channel, float x) const;     // x clamped to [0, 1]; linear interpolation
  float inverse(int channel, float y) const;   // by interpolation of the monotone table
  Vec3f apply(const Vec3f& x) const { return {apply(0, x.x), apply(1, x.y), apply(2, x.z)}; }
  Vec3f inverse(const Vec3f& y) const { return {inverse(0, y.x), inverse(1, y.y), inverse(2, y.z)}; }
  CrfTable table() const;

 private:
  std::array<std::vector<float>, 3> curve_;
};

// Linear-interpolated value of a table curve at x in [0, 1].
float crf_table_at(const std::vector<float>& curve, float x);

// Mean squared difference of two camera-response tables sampled at `samples` points of [0, 1],
// over the three channels (both resampled by linear interpolation, so tables of different
// lengths compare): the evaluation's crf_l2 (eval.render_metrics) and ipt.true_response's
// table_l2. Throws std::invalid_argument when either is empty.
double crf_l2(const CrfTable& fitted, const CrfTable& truth, int samples = 1024);

// LDR = quantise8(CRF(clip(exposure * HDR, 0, 1))), returned as bytes / 255.
Image synthesize_ldr(const Image& hdr, float exposure, const Crf& crf);

}  // namespace iif
