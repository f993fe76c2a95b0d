// Per-(segment, candidate) affine transforms into the shared base space (docs/method.md §3), and
// the assignment logits of the Laplace fit (docs/method.md §4). Shapes follow the published code.
#pragma once
#include <cstdint>
#include <utility>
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

  // Mean over (segment, candidate) of trace(A) / 3: how much texture contrast the albedo
  // transforms keep (1 = identity; below 1 they flatten the candidates). A diagnostic.
  double mean_albedo_gain() const {
    double sum = 0;
    const size_t n = size_t(S) * size_t(K);
    for (size_t i = 0; i < n; ++i) sum += (albedo[i * 12 + 0] + albedo[i * 12 + 5] + albedo[i * 12 + 10]) / 3.0;
    return n ? sum / double(n) : 1.0;
  }

  Alignment() = default;
  // Values are not copyable in general (the cached hash); an Alignment is copied before it is
  // shared (e.g. make_shared<Alignment>(Alignment::identity(S, K))), so copies start unhashed.
  Alignment(const Alignment& o)
      : TypedValue<Alignment>(), S(o.S), K(o.K), albedo(o.albedo), roughness(o.roughness), metallic(o.metallic),
        logits(o.logits) {}
  Alignment(Alignment&& o) noexcept
      : TypedValue<Alignment>(), S(o.S), K(o.K), albedo(std::move(o.albedo)), roughness(std::move(o.roughness)),
        metallic(std::move(o.metallic)), logits(std::move(o.logits)) {}

  static Alignment identity(int S, int K);
  float* roughness_at(int s, int k) { return &roughness[(size_t(s) * K + k) * 2]; }
  const float* roughness_at(int s, int k) const { return &roughness[(size_t(s) * K + k) * 2]; }
  float* metallic_at(int s, int k) { return &metallic[(size_t(s) * K + k) * 2]; }
  const float* metallic_at(int s, int k) const { return &metallic[(size_t(s) * K + k) * 2]; }
  float* logits_at(int s, int k) { return &logits[(size_t(s) * K + k) * 3]; }
  const float* logits_at(int s, int k) const { return &logits[(size_t(s) * K + k) * 3]; }
  float* albedo_at(int s, int k) { return &albedo[(size_t(s) * K + k) * 12]; }
  const float* albedo_at(int s, int k) const { return &albedo[(size_t(s) * K + k) * 12]; }

  void serialize(Writer& w) const override;
  static std::shared_ptr<const Alignment> deserialize(Reader& r);
};

}  // namespace iif
