#include "fusion/alignment.h"

#include "iif/registry.h"

namespace iif {

Alignment Alignment::identity(int S, int K) {
  Alignment a;
  a.S = S;
  a.K = K;
  const size_t n = size_t(S) * size_t(K);
  a.albedo.assign(n * 12, 0.0f);
  a.roughness.assign(n * 2, 0.0f);
  a.metallic.assign(n * 2, 0.0f);
  a.logits.assign(n * 3, 0.0f);
  for (size_t i = 0; i < n; ++i) {
    float* A = &a.albedo[i * 12];
    A[0] = A[5] = A[10] = 1.0f;  // [A | t] rows: (1 0 0 0), (0 1 0 0), (0 0 1 0)
    a.roughness[i * 2] = 1.0f;
    a.metallic[i * 2] = 1.0f;
  }
  return a;
}

void Alignment::serialize(Writer& w) const {
  w.pod<int32_t>(S);
  w.pod<int32_t>(K);
  w.vec(albedo);
  w.vec(roughness);
  w.vec(metallic);
  w.vec(logits);
}

std::shared_ptr<const Alignment> Alignment::deserialize(Reader& r) {
  auto a = std::make_shared<Alignment>();
  a->S = r.pod<int32_t>();
  a->K = r.pod<int32_t>();
  a->albedo = r.vec<float>();
  a->roughness = r.vec<float>();
  a->metallic = r.vec<float>();
  a->logits = r.vec<float>();
  if (a->S < 0 || a->K < 0) throw FormatError("Alignment: negative extents");
  const size_t n = size_t(a->S) * size_t(a->K);
  if (a->albedo.size() != n * 12 || a->roughness.size() != n * 2 || a->metallic.size() != n * 2 ||
      a->logits.size() != n * 3)
    throw FormatError("Alignment: array sizes do not match S x K");
  return a;
}

IIF_REGISTER_TYPE(Alignment);

}  // namespace iif
