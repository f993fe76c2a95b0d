// Per-(segment, candidate) affine transforms into the shared base space (METHOD §2), and the
// assignment logits of the Laplace fit (METHOD §3). Shapes follow the published code.
#pragma once
#include <cstdint>
#include <vector>

#include "iif/value.h"

namespace iif {

class Alignment final : public TypedValue<Alignment> {
 public:
  static constexpr const char* kTypeName = "Alignment";
  static constexpr uint32_t kTypeVersion = 1;
  static constexpr const char* kTypeDoc = "per-(segment, candidate) affine transforms and assignment logits";

  int S = 0, K = 0;
  std::vector<float> albedo;     // [S][K][3][4] row-major [A | t]
  std::vector<float> roughness;  // [S][K][2]   (alpha, beta)
  std::vector<float> metallic;   // [S][K][2]
  std::vector<float> logits;     // [S][K][3]   groups: albedo, roughness, metallic; init 0

  static Alignment identity(int S, int K);
  float* albedo_at(int s, int k) { return &albedo[(size_t(s) * K + k) * 12]; }
  const float* albedo_at(int s, int k) const { return &albedo[(size_t(s) * K + k) * 12]; }

  void serialize(Writer& w) const override;
  static std::shared_ptr<const Alignment> deserialize(Reader& r);
};

}  // namespace iif
