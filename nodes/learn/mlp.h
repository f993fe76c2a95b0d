// The NGP decoder of docs/method.md §5.1: in -> 64 -> 64 -> 10, ReLU hidden layers, no biases (as
// tiny-cuda-nn's fully fused MLP, which Instant-NGP-based pipelines use). The 10 raw outputs go
// through the sigmoid heads in laplace.h.
//
// Forward and backward run on blocks of rays as small matrix products whose inner loops run
// over 64 contiguous floats, so the compiler vectorises them. Weights are stored input-major
// ([in][out]); transposed copies (refresh_transposes) make the backward's input gradient
// contiguous too.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

namespace iif {

class Mlp {
 public:
  static constexpr int kHidden = 64;
  static constexpr int kOut = 10;
  static constexpr int kOutPadded = 12;  // layer-3 outputs padded to three 4-float vectors

  Mlp() = default;
  Mlp(int in_dim, uint64_t seed);  // Xavier-uniform weights

  int in_dim() const { return in_; }
  size_t num_params() const { return params_.size(); }
  std::vector<float>& params() { return params_; }
  const std::vector<float>& params() const { return params_; }
  // Offsets of the three weight matrices inside params().
  size_t w1_offset() const { return 0; }
  size_t w2_offset() const { return size_t(in_) * kHidden; }
  size_t w3_offset() const { return w2_offset() + size_t(kHidden) * kHidden; }

  // Call after every change of params() before backward().
  void refresh_transposes();

  // x [B][in] -> h1 [B][64], h2 [B][64] (post-ReLU), out [B][10].
  void forward(const float* x, int B, float* h1, float* h2, float* out) const;
  // The same, ray by ray (the definition forward() is tested against bit for bit).
  void forward_reference(const float* x, int B, float* h1, float* h2, float* out) const;
  // Accumulates dL/dparams into grad (layout of params()); writes dx [B][in] when dx != nullptr.
  void backward(const float* x, const float* h1, const float* h2, const float* dout, int B, float* grad,
                float* dx) const;
  // The same, ray by ray (the definition backward() is tested against bit for bit).
  void backward_reference(const float* x, const float* h1, const float* h2, const float* dout, int B, float* grad,
                          float* dx) const;

 private:
  int in_ = 0;
  std::vector<float> params_;
  std::vector<float> w1t_, w2t_, w3t_;  // [out][in]
  std::vector<float> w3p_;  // W3 [in][kOutPadded], zero padding (forward's layer 3)
};

}  // namespace iif
