#include "learn/ngp_field.h"

#include <vector>

namespace iif {

void NgpField::query(int /*view*/, const Vec3f* points, const int32_t* /*objects*/, size_t n,
                     MaterialSample* out) const {
  std::vector<PredictedLaplace> pred(n);
  model_.predict(points, n, pred.data());
  for (size_t i = 0; i < n; ++i) {
    const PredictedLaplace& p = pred[i];
    MaterialSample& s = out[i];
    s.albedo = {p.mu[0], p.mu[1], p.mu[2]};
    s.roughness = p.mu[3];
    s.metallic = p.mu[4];
    s.albedo_scale = {p.b[0], p.b[1], p.b[2]};
    s.roughness_scale = p.b[3];
    s.metallic_scale = p.b[4];
  }
}

void NgpField::serialize(Writer& w) const {
  w.str(kKind);
  model_.serialize(w);
}

std::shared_ptr<const MaterialField> NgpField::load(Reader& r) {
  return std::make_shared<NgpField>(NgpModel::deserialize(r));
}

Hash128 NgpField::compute_hash() const {
  const auto& c = model_.grid.config();
  Hasher h;
  h.str(kKind);
  h.pod(int32_t(c.levels)).pod(int32_t(c.log2_table)).pod(int32_t(c.base_resolution)).pod(c.per_level_scale);
  h.pod(model_.cube.lo).pod(model_.cube.hi);
  h.hash(hash_bytes(model_.grid.params().data(), model_.grid.params().size() * sizeof(float)));
  h.hash(hash_bytes(model_.mlp.params().data(), model_.mlp.params().size() * sizeof(float)));
  return h.finish();
}

namespace {
// Registers the loader when this object file is linked (the node file references NgpField).
const bool kRegistered = [] {
  MaterialField::register_kind(NgpField::kKind, &NgpField::load);
  return true;
}();
}  // namespace

}  // namespace iif
