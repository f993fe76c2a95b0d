// A constant MaterialField for the tests of what wraps or reads one (the per-object fit's field,
// the refined-albedo field, the refinement's observations, the emitter reflection): one
// registered kind, "ipt_test_constant", serialised with its sample so a round trip restores it.
#pragma once
#include <memory>
#include <string>

#include "fusion/material_field.h"

namespace iif::ipt::test_support {

inline MaterialSample constant_sample(Vec3f albedo, float roughness, float metallic) {
  MaterialSample m;
  m.albedo = albedo;
  m.roughness = roughness;
  m.metallic = metallic;
  return m;
}

class ConstantField final : public MaterialField {
 public:
  static constexpr const char* kKind = "ipt_test_constant";
  explicit ConstantField(MaterialSample m = constant_sample(Vec3f(0.5f, 0.4f, 0.3f), 0.6f, 0.2f)) : m_(m) {}
  void query(int, const Vec3f*, const int32_t*, size_t n, MaterialSample* out) const override {
    for (size_t i = 0; i < n; ++i) out[i] = m_;
  }
  std::string kind() const override { return kKind; }
  void serialize(Writer& w) const override {
    w.str(kind());
    w.pod(m_);
  }
  static std::shared_ptr<const MaterialField> load(Reader& r) { return std::make_shared<ConstantField>(r.pod<MaterialSample>()); }
  // Once per test binary, before a field holding one is deserialised.
  static void register_kind() { MaterialField::register_kind(kKind, &load); }

 private:
  MaterialSample m_;
};

}  // namespace iif::ipt::test_support
