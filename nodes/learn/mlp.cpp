#include "learn/mlp.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "core/rng.h"
#include "learn/multiversion.h"

namespace iif {

// The hot loops are multiversioned (AVX2 + FMA where the CPU has it): multiversion.h.

namespace {
constexpr int H = Mlp::kHidden;
constexpr int O = Mlp::kOut;

void transpose(const float* w, int rows, int cols, std::vector<float>& out) {
  out.resize(size_t(rows) * cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) out[size_t(c) * rows + r] = w[size_t(r) * cols + c];
}

// y[j] = relu(sum_i x[i] w[i][j]) for j < 64.
[[gnu::always_inline]] inline void dense_relu(const float* __restrict x, int in, const float* __restrict w, float* __restrict y) {
  float acc[H] = {};
  for (int i = 0; i < in; ++i) {
    const float xi = x[i];
    const float* wi = w + size_t(i) * H;
    for (int j = 0; j < H; ++j) acc[j] += xi * wi[j];
  }
  for (int j = 0; j < H; ++j) y[j] = acc[j] > 0.0f ? acc[j] : 0.0f;
}

typedef float F4v __attribute__((vector_size(16), aligned(4), may_alias));
// An empty asm that claims to change the products: the compiler must round them before the
// sums, so it cannot fuse product and sum into an FMA in the AVX2 + FMA clone.
[[gnu::always_inline]] inline void keep_rounded(F4v (&p)[3]) {
#if defined(__x86_64__) || defined(__i386__)
  asm("" : "+x"(p[0]), "+x"(p[1]), "+x"(p[2]));
#else
  asm("" : "+w"(p[0]), "+w"(p[1]), "+w"(p[2]));
#endif
}
// out [B][10] = h2 [B][64] W3, W3 padded to [64][Mlp::kOutPadded].
[[gnu::always_inline]] inline void layer3(const float* __restrict w3p, const float* __restrict h2, int B, float* __restrict out) {
  int b = 0;
  for (; b + 1 < B; b += 2) {
    const float* ha = h2 + size_t(b) * H;
    const float* hb = ha + H;
    F4v a[3] = {}, c[3] = {};
    for (int j = 0; j < H; ++j) {
      const F4v* w = reinterpret_cast<const F4v*>(w3p + size_t(j) * Mlp::kOutPadded);
      F4v pa[3], pc[3];
      for (int q = 0; q < 3; ++q) pa[q] = ha[j] * w[q], pc[q] = hb[j] * w[q];
      keep_rounded(pa);
      keep_rounded(pc);
      for (int q = 0; q < 3; ++q) a[q] += pa[q], c[q] += pc[q];
    }
    for (int o = 0; o < O; ++o) out[size_t(b) * O + o] = a[o / 4][o % 4], out[size_t(b + 1) * O + o] = c[o / 4][o % 4];
  }
  for (; b < B; ++b) {
    const float* hb = h2 + size_t(b) * H;
    F4v a[3] = {};
    for (int j = 0; j < H; ++j) {
      const F4v* w = reinterpret_cast<const F4v*>(w3p + size_t(j) * Mlp::kOutPadded);
      F4v pa[3];
      for (int q = 0; q < 3; ++q) pa[q] = hb[j] * w[q];
      keep_rounded(pa);
      for (int q = 0; q < 3; ++q) a[q] += pa[q];
    }
    for (int o = 0; o < O; ++o) out[size_t(b) * O + o] = a[o / 4][o % 4];
  }
}

typedef float F8v __attribute__((vector_size(32), aligned(4), may_alias));
// Why the weight-gradient sums below need no test for a zero activation although the reference
// skips them: a skipped term is a_i * d = ±0, and g + ±0 == g bit for bit unless g is -0 (or d is
// not finite). A round-to-nearest sum is -0 only when both addends are, so an accumulator that
// starts at +0 (the trainer zeroes its gradients) or at any nonzero value never becomes -0; and a
// non-finite d is a diverged step whose other rows are inf/NaN already. The select this replaces
// cost as much as the FMA it guarded.
//
// g[i][0..64) += a[b][i] * d[b][0..64) for rays b = 0..nb in order, for rows i < rows:
// backward_reference's per-ray `if (a_i != 0) g[j] += a_i * d[j]` (same expression, so the same
// fusing into FMA in each clone), with the rows' accumulators held in registers across rays.
[[gnu::always_inline]] inline void accumulate_outer(float* __restrict g, int rows, const float* __restrict a,
                                                    int a_stride, const float (*__restrict d)[H], int nb) {
#define load(p) (*reinterpret_cast<const F8v*>(p))
#define store(p, v) (*reinterpret_cast<F8v*>(p) = (v))
  int i = 0;
  for (; i + 4 <= rows; i += 4)
    for (int j = 0; j < H; j += 16) {
      F8v acc[4][2];
      for (int r = 0; r < 4; ++r) acc[r][0] = load(g + size_t(i + r) * H + j), acc[r][1] = load(g + size_t(i + r) * H + j + 8);
      for (int b = 0; b < nb; ++b) {
        const F8v d0 = load(d[b] + j), d1 = load(d[b] + j + 8);
        for (int r = 0; r < 4; ++r) {
          const float h = a[size_t(b) * a_stride + i + r];
          const F8v hv = {h, h, h, h, h, h, h, h};
          acc[r][0] = acc[r][0] + hv * d0;
          acc[r][1] = acc[r][1] + hv * d1;
        }
      }
      for (int r = 0; r < 4; ++r) store(g + size_t(i + r) * H + j, acc[r][0]), store(g + size_t(i + r) * H + j + 8, acc[r][1]);
    }
  for (; i < rows; ++i) {
    F8v acc[H / 8];
    for (int q = 0; q < H / 8; ++q) acc[q] = load(g + size_t(i) * H + 8 * q);
    for (int b = 0; b < nb; ++b) {
      const float h = a[size_t(b) * a_stride + i];
      const F8v hv = {h, h, h, h, h, h, h, h};
      for (int q = 0; q < H / 8; ++q) acc[q] = acc[q] + hv * load(d[b] + 8 * q);
    }
    for (int q = 0; q < H / 8; ++q) store(g + size_t(i) * H + 8 * q, acc[q]);
  }
#undef load
#undef store
}

// g3[j][o] += h2[b][j] * dout[b][o] for rays b = 0..nb in order (zero h2 need no test: above):
// backward_reference's per-ray `if (hj != 0) g[o] += hj * db[o]`, computed on the transposed
// layout (8 hidden units per vector, two outputs at a time) with the accumulators in registers.
static_assert(O % 2 == 0 && H % 32 == 0, "accumulate_layer3 takes outputs in pairs, hidden units in 32s");
[[gnu::always_inline]] inline void accumulate_layer3(float* __restrict g3, const float* __restrict h2,
                                                     const float* __restrict dout, int nb) {
  for (int o0 = 0; o0 < O; o0 += 2)
    for (int j0 = 0; j0 < H; j0 += 32) {
      F8v acc[2][4];
      for (int q = 0; q < 2; ++q)
        for (int v = 0; v < 4; ++v)
          for (int l = 0; l < 8; ++l) acc[q][v][l] = g3[size_t(j0 + 8 * v + l) * O + o0 + q];
      for (int b = 0; b < nb; ++b) {
        const float e0 = dout[size_t(b) * O + o0], e1 = dout[size_t(b) * O + o0 + 1];
        const F8v d0 = {e0, e0, e0, e0, e0, e0, e0, e0}, d1 = {e1, e1, e1, e1, e1, e1, e1, e1};
        for (int v = 0; v < 4; ++v) {
          const F8v h = *reinterpret_cast<const F8v*>(h2 + size_t(b) * H + j0 + 8 * v);
          acc[0][v] = acc[0][v] + h * d0;
          acc[1][v] = acc[1][v] + h * d1;
        }
      }
      for (int q = 0; q < 2; ++q)
        for (int v = 0; v < 4; ++v)
          for (int l = 0; l < 8; ++l) g3[size_t(j0 + 8 * v + l) * O + o0 + q] = acc[q][v][l];
    }
}

// y[i0 .. i0 + 8V) of matvec below: V independent eight-float accumulator chains over the m
// terms kept (the k listed in keep, or every k < m without kSkipZero).
template <int V, bool kSkipZero>
[[gnu::always_inline]] inline void matvec_block(const float* __restrict d, const int* keep, int m,
                                                const float* __restrict rows, int row_stride, int i0,
                                                float* __restrict y) {
  F8v a[V] = {};
  for (int q = 0; q < m; ++q) {
    const int k = kSkipZero ? keep[q] : q;
    const float dk = d[k];
    const F8v dv = {dk, dk, dk, dk, dk, dk, dk, dk};
    const float* r = rows + size_t(k) * row_stride + i0;
    for (int v = 0; v < V; ++v) a[v] = a[v] + dv * *reinterpret_cast<const F8v*>(r + 8 * v);
  }
  for (int v = 0; v < V; ++v) *reinterpret_cast<F8v*>(y + i0 + 8 * v) = a[v];
}

// y[0..n) = Σ_k d[k] · rows[k][0..n), k in order from +0, skipping d[k] == 0 when kSkipZero:
// the reference loops' `y[i] = 0; for k: [if (d != 0)] y[i] += d * row_k[i]` (same expression per
// entry, so the same FMA fusing in each clone), with y held in registers across k instead of
// in memory. The terms kept are listed first without a branch: behind a ReLU about half of d is
// zero in no pattern a branch predictor can learn, and a test per k per output block cost a
// misprediction every other k. With kSkipZero, K <= Mlp::kHidden (d is dout, dh2 or dh1).
// Outputs go 64 at a time where there are that many: eight chains keep both FMA pipes busy
// (four wait on the FMA latency half of the time).
template <bool kSkipZero>
[[gnu::always_inline]] inline void matvec(const float* __restrict d, int K, const float* __restrict rows,
                                          int row_stride, float* __restrict y, int n) {
  int keep[kSkipZero ? H : 1];
  int m = K;
  assert(!kSkipZero || K <= H);
  if (kSkipZero) {
    m = 0;
    for (int k = 0; k < K; ++k) {
      keep[m] = k;
      m += int(d[k] != 0.0f);
    }
  }
  int i0 = 0;
  for (; i0 + 64 <= n; i0 += 64) matvec_block<8, kSkipZero>(d, keep, m, rows, row_stride, i0, y);
  for (; i0 + 32 <= n; i0 += 32) matvec_block<4, kSkipZero>(d, keep, m, rows, row_stride, i0, y);
  for (; i0 + 8 <= n; i0 += 8) matvec_block<1, kSkipZero>(d, keep, m, rows, row_stride, i0, y);
  for (; i0 < n; ++i0) {
    float a = 0.0f;
    for (int q = 0; q < m; ++q) {
      const int k = kSkipZero ? keep[q] : q;
      a += d[k] * rows[size_t(k) * row_stride + i0];
    }
    y[i0] = a;
  }
}
}  // namespace

Mlp::Mlp(int in_dim, uint64_t seed) : in_(in_dim) {
  if (in_dim < 1) throw std::invalid_argument("mlp: input dimension must be >= 1");
  params_.resize(size_t(in_) * H + size_t(H) * H + size_t(H) * O);
  Pcg32 rng(seed, 0x6d6c70ull);  // "mlp"
  auto init = [&](size_t off, int fan_in, int fan_out) {
    const float s = std::sqrt(6.0f / float(fan_in + fan_out));
    for (size_t i = 0; i < size_t(fan_in) * fan_out; ++i) params_[off + i] = (rng.uniform() * 2.0f - 1.0f) * s;
  };
  init(w1_offset(), in_, H);
  init(w2_offset(), H, H);
  init(w3_offset(), H, O);
  refresh_transposes();
}

void Mlp::refresh_transposes() {
  transpose(params_.data() + w1_offset(), in_, H, w1t_);
  transpose(params_.data() + w2_offset(), H, H, w2t_);
  transpose(params_.data() + w3_offset(), H, O, w3t_);
  w3p_.assign(size_t(H) * kOutPadded, 0.0f);
  for (int j = 0; j < H; ++j)
    for (int o = 0; o < O; ++o) w3p_[size_t(j) * kOutPadded + o] = params_[w3_offset() + size_t(j) * O + o];
}

IIF_MULTIVERSION void Mlp::forward(const float* x, int B, float* h1, float* h2, float* out) const {
  const float* w1 = params_.data() + w1_offset();
  const float* w2 = params_.data() + w2_offset();
  // Hidden layers: y[j] = relu(Σ_i x[i] w[i][j]), i in order from +0.
  for (int b = 0; b < B; ++b) {
    float* y1 = h1 + size_t(b) * H;
    matvec<false>(x + size_t(b) * in_, in_, w1, H, y1, H);
    for (int j = 0; j < H; ++j) y1[j] = y1[j] > 0.0f ? y1[j] : 0.0f;
    float* y2 = h2 + size_t(b) * H;
    matvec<false>(y1, H, w2, H, y2, H);
    for (int j = 0; j < H; ++j) y2[j] = y2[j] > 0.0f ? y2[j] : 0.0f;
  }
  // Layer 3 after the hidden layers of the whole block: out = h2 W3 with every product rounded
  // and summed in j order from +0 (what the former one-output-at-a-time loop computed: GCC
  // vectorised its products and kept the in-order sum, so nothing was fused). Outputs and two
  // rays at a time are independent chains instead of 10 serial ones per ray.
  layer3(w3p_.data(), h2, B, out);
}

// The former ray-by-ray forward (hidden layers through an accumulator array, layer 3 one output
// at a time through the transposed W3): what forward() is tested against, bit for bit.
IIF_MULTIVERSION void Mlp::forward_reference(const float* x, int B, float* h1, float* h2, float* out) const {
  const float* w1 = params_.data() + w1_offset();
  const float* w2 = params_.data() + w2_offset();
  const float* w3t = w3t_.data();
  for (int b = 0; b < B; ++b) {
    dense_relu(x + size_t(b) * in_, in_, w1, h1 + size_t(b) * H);
    dense_relu(h1 + size_t(b) * H, H, w2, h2 + size_t(b) * H);
    const float* hb = h2 + size_t(b) * H;
    for (int o = 0; o < O; ++o) {
      float acc = 0;
      const float* wo = w3t + size_t(o) * H;
      for (int j = 0; j < H; ++j) acc += hb[j] * wo[j];
      out[size_t(b) * O + o] = acc;
    }
  }
}

IIF_MULTIVERSION void Mlp::backward(const float* x, const float* h1, const float* h2, const float* dout, int B, float* grad,
                   float* dx) const {
  // backward_reference's arithmetic, reordered: per ray, the vector-matrix products (dh2, dh1,
  // dx) and the small layer-3 gradient; then, per block of rays, the layer-1 and layer-2 weight
  // gradients as register-blocked outer-product sums, each gradient entry still accumulating the
  // rays in order (so bit-identical), but loaded and stored once per block instead of once per ray.
  float* g1 = grad + w1_offset();
  float* g2 = grad + w2_offset();
  float* g3 = grad + w3_offset();
  const float* w3t = w3t_.data();
  const float* w2t = w2t_.data();
  const float* w1t = w1t_.data();
  constexpr int kRays = 64;
  alignas(32) float dh2s[kRays][H], dh1s[kRays][H];
  for (int b0 = 0; b0 < B; b0 += kRays) {
    const int nb = std::min(kRays, B - b0);
    for (int r = 0; r < nb; ++r) {
      const int b = b0 + r;
      const float* h1b = h1 + size_t(b) * H;
      const float* h2b = h2 + size_t(b) * H;
      const float* db = dout + size_t(b) * O;
      float* dh2 = dh2s[r];
      float* dh1 = dh1s[r];
      matvec<true>(db, O, w3t, H, dh2, H);
      for (int j = 0; j < H; ++j) dh2[j] = h2b[j] > 0.0f ? dh2[j] : 0.0f;
      matvec<true>(dh2, H, w2t, H, dh1, H);
      for (int j = 0; j < H; ++j) dh1[j] = h1b[j] > 0.0f ? dh1[j] : 0.0f;
      if (dx) matvec<true>(dh1, H, w1t, in_, dx + size_t(b) * in_, in_);
    }
    accumulate_layer3(g3, h2 + size_t(b0) * H, dout + size_t(b0) * O, nb);
    accumulate_outer(g2, H, h1 + size_t(b0) * H, H, dh2s, nb);
    accumulate_outer(g1, in_, x + size_t(b0) * in_, in_, dh1s, nb);
  }
}

IIF_MULTIVERSION void Mlp::backward_reference(const float* x, const float* h1, const float* h2, const float* dout, int B, float* grad,
                                                  float* dx) const {
  float* g1 = grad + w1_offset();
  float* g2 = grad + w2_offset();
  float* g3 = grad + w3_offset();
  const float* w3t = w3t_.data();
  const float* w2t = w2t_.data();
  const float* w1t = w1t_.data();
  float dh2[H], dh1[H];
  for (int b = 0; b < B; ++b) {
    const float* xb = x + size_t(b) * in_;
    const float* h1b = h1 + size_t(b) * H;
    const float* h2b = h2 + size_t(b) * H;
    const float* db = dout + size_t(b) * O;
    // layer 3: out = h2 W3
    for (int j = 0; j < H; ++j) dh2[j] = 0;
    for (int o = 0; o < O; ++o) {
      const float d = db[o];
      if (d == 0.0f) continue;
      const float* wo = w3t + size_t(o) * H;
      for (int j = 0; j < H; ++j) dh2[j] += d * wo[j];
    }
    for (int j = 0; j < H; ++j) {
      const float hj = h2b[j];
      if (hj == 0.0f) continue;
      float* g = g3 + size_t(j) * O;
      for (int o = 0; o < O; ++o) g[o] += hj * db[o];
    }
    for (int j = 0; j < H; ++j) dh2[j] = h2b[j] > 0.0f ? dh2[j] : 0.0f;
    // layer 2: h2 = relu(h1 W2)
    for (int j = 0; j < H; ++j) dh1[j] = 0;
    for (int k = 0; k < H; ++k) {
      const float d = dh2[k];
      if (d == 0.0f) continue;
      const float* wk = w2t + size_t(k) * H;
      for (int j = 0; j < H; ++j) dh1[j] += d * wk[j];
    }
    for (int i = 0; i < H; ++i) {
      const float hi = h1b[i];
      if (hi == 0.0f) continue;
      float* g = g2 + size_t(i) * H;
      for (int j = 0; j < H; ++j) g[j] += hi * dh2[j];
    }
    for (int j = 0; j < H; ++j) dh1[j] = h1b[j] > 0.0f ? dh1[j] : 0.0f;
    // layer 1: h1 = relu(x W1)
    for (int i = 0; i < in_; ++i) {
      const float xi = xb[i];
      if (xi == 0.0f) continue;
      float* g = g1 + size_t(i) * H;
      for (int j = 0; j < H; ++j) g[j] += xi * dh1[j];
    }
    if (dx) {
      float* dxb = dx + size_t(b) * in_;
      for (int i = 0; i < in_; ++i) dxb[i] = 0;
      for (int k = 0; k < H; ++k) {
        const float d = dh1[k];
        if (d == 0.0f) continue;
        const float* wk = w1t + size_t(k) * in_;
        for (int i = 0; i < in_; ++i) dxb[i] += d * wk[i];
      }
    }
  }
}

}  // namespace iif
