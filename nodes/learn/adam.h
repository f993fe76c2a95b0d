// Adam (Kingma & Ba 2015) exactly as torch.optim.Adam computes it (no weight decay, no amsgrad):
//   m = b1 m + (1-b1) g,  v = b2 v + (1-b2) g²,
//   p -= lr / (1-b1^t) · m / (sqrt(v) / sqrt(1-b2^t) + eps).
// One AdamState per parameter array; the step counter t is shared by the caller.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

namespace iif {

struct AdamConfig {
  float beta1 = 0.9f, beta2 = 0.999f, eps = 1e-8f;
};

struct AdamState {
  std::vector<float> m, v;
  void resize(size_t n) {
    m.assign(n, 0.0f);
    v.assign(n, 0.0f);
  }
};

// Updates p[0..n) with gradient g at step t >= 1; when zero_grad, also sets g to 0 (fused: one pass
// over memory instead of two). Parallel over chunks when n is large; the result does not depend on
// the thread count (elementwise).
void adam_update(float* p, float* g, AdamState& s, size_t n, float lr, int64_t t, const AdamConfig& c,
                 bool zero_grad = true);
// The same update float by float, serially: the definition adam_update (4-float vectors) is
// tested against bit for bit.
void adam_update_reference(float* p, float* g, AdamState& s, size_t n, float lr, int64_t t, const AdamConfig& c,
                           bool zero_grad = true);

// Lazy ("sparse") Adam: only entries whose bit is set in `touched` (one bit per float) are updated;
// the others keep p, m and v unchanged (torch.optim.SparseAdam semantics). Clears the bits it
// consumed and zeroes the consumed gradients.
// Updates 4-float groups and prefetches ahead; bit-identical to adam_update_lazy_reference.
void adam_update_lazy(float* p, float* g, AdamState& s, size_t n, uint64_t* touched, float lr, int64_t t,
                      const AdamConfig& c);
// The same update float by float, serially: the definition the fast kernel is tested against.
void adam_update_lazy_reference(float* p, float* g, AdamState& s, size_t n, uint64_t* touched, float lr, int64_t t,
                                const AdamConfig& c);

}  // namespace iif
