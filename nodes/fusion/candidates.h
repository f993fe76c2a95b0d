// K single-view PBR candidates per view, 8 bits per channel as the estimator writes them.
// Channel layout per pixel: albedo R, G, B, roughness, metallic (5 bytes).
#pragma once
#include <cstdint>
#include <utility>
#include <vector>

#include "iif/value.h"

namespace iif {

constexpr int kCandidateChannels = 5;

class Candidates final : public TypedValue<Candidates> {
 public:
  static constexpr const char* kTypeName = "Candidates";
  static constexpr uint32_t kTypeVersion = 1;
  static constexpr const char* kTypeDoc = "K 8-bit albedo/roughness/metallic candidates per view";

  struct PerView {
    int width = 0, height = 0;
    std::vector<uint8_t> data;  // [K][H][W][5]
  };
  Candidates() = default;
  // Copies start unhashed (values are copied only before they are shared).
  Candidates(const Candidates& o) : TypedValue<Candidates>(), K(o.K), views(o.views) {}
  Candidates(Candidates&& o) noexcept : TypedValue<Candidates>(), K(o.K), views(std::move(o.views)) {}

  int K = 0;
  // One entry per scene view. A view without candidates (an exposure bracket, which a single-view
  // predictor cannot read: fusion.import_candidates) has an empty entry: width 0, no data; the
  // segments give it no pixels (fusion.segments), so no stage reads it.
  std::vector<PerView> views;

  bool has_view(size_t v) const { return v < views.size() && !views[v].data.empty(); }

  const uint8_t* pixel(size_t view, int k, int x, int y) const {
    const auto& v = views[view];
    return &v.data[((size_t(k) * v.height + y) * v.width + x) * kCandidateChannels];
  }
  // Linear value in [0, 1] (stored linear, no gamma: docs/method.md §2).
  static float decode(uint8_t b) { return b * (1.0f / 255.0f); }

  void serialize(Writer& w) const override;
  static std::shared_ptr<const Candidates> deserialize(Reader& r);

 protected:
  // Streams the bytes into the hasher instead of serialising a multi-GB copy first.
  Hash128 compute_hash() const override;
};

}  // namespace iif
