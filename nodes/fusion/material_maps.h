// Per-view material images: what a MaterialField looks like from each training camera (the
// evaluation protocol's renders, docs/method.md §11.1) or the per-pixel Laplace reference of
// docs/method.md §4. Background pixels are 0 in every map.
#pragma once
#include <cstdint>
#include <memory>
#include <vector>

#include "core/image.h"
#include "iif/value.h"

namespace iif {

struct ViewMaps {
  Image albedo;           // 3 channels, linear
  Image roughness;        // 1 channel
  Image metallic;         // 1 channel
  Image albedo_scale;     // 3 channels: Laplace scale heads (uncertainty); may be empty
  Image roughness_scale;  // 1 channel; may be empty
  Image metallic_scale;   // 1 channel; may be empty

  // All six images at width x height, zero filled.
  static ViewMaps zeros(int width, int height);
};

class MaterialMaps final : public TypedValue<MaterialMaps> {
 public:
  static constexpr const char* kTypeName = "MaterialMaps";
  static constexpr uint32_t kTypeVersion = 1;
  static constexpr const char* kTypeDoc = "per-view albedo/roughness/metallic (+ scale) images";

  std::vector<ViewMaps> views;

  MaterialMaps() = default;
  explicit MaterialMaps(std::vector<ViewMaps> v) : views(std::move(v)) {}
  // Copies start unhashed (values are copied only before they are shared).
  MaterialMaps(const MaterialMaps& o) : TypedValue<MaterialMaps>(), views(o.views) {}
  MaterialMaps(MaterialMaps&& o) noexcept : TypedValue<MaterialMaps>(), views(std::move(o.views)) {}

  void serialize(Writer& w) const override;
  static std::shared_ptr<const MaterialMaps> deserialize(Reader& r);
};

}  // namespace iif
