// MaterialField of kind "ngp": the trained neural field of distribution matching (docs/method.md
// §5). Queries return the mean heads (base albedo / roughness / metallic) and the Laplace scale
// heads (uncertainty). Serialised as: kind "ngp", grid configuration, scene cube, table, MLP
// weights (ngp_model.h).
#pragma once
#include <memory>
#include <string>

#include "fusion/material_field.h"
#include "learn/ngp_model.h"

namespace iif {

class NgpField final : public MaterialField {
 public:
  static constexpr const char* kKind = "ngp";
  explicit NgpField(NgpModel model) : model_(std::move(model)) {}

  void query(int view, const Vec3f* points, const int32_t* objects, size_t n, MaterialSample* out) const override;
  std::string kind() const override { return kKind; }
  void serialize(Writer& w) const override;
  static std::shared_ptr<const MaterialField> load(Reader& r);  // after the kind tag

  const NgpModel& model() const { return model_; }

 protected:
  // Hash the parameters directly instead of serialising a copy of a 100+ MB table first.
  Hash128 compute_hash() const override;

 private:
  NgpModel model_;
};

}  // namespace iif
