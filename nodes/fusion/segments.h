// Segments: one object as seen in one view, s = (view, object) (docs/method.md §1.1). Alignment
// transforms and assignment logits are indexed by segment.
#pragma once
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "iif/value.h"

namespace iif {

class Segments final : public TypedValue<Segments> {
 public:
  static constexpr const char* kTypeName = "Segments";
  static constexpr uint32_t kTypeVersion = 1;
  static constexpr const char* kTypeDoc = "(view, object) segments and the per-pixel segment index";

  struct Segment {
    int32_t view = 0, object = 0;
    int64_t pixels = 0;
  };
  Segments() = default;
  // Copies start unhashed (values are copied only before they are shared).
  Segments(const Segments& o) : TypedValue<Segments>(), segments(o.segments), pixel_segment(o.pixel_segment) {}
  Segments(Segments&& o) noexcept
      : TypedValue<Segments>(), segments(std::move(o.segments)), pixel_segment(std::move(o.pixel_segment)) {}

  std::vector<Segment> segments;
  std::vector<std::vector<int32_t>> pixel_segment;  // per view, H*W, -1 = background; empty: a view without candidates
  size_t size() const { return segments.size(); }

  void serialize(Writer& w) const override;
  static std::shared_ptr<const Segments> deserialize(Reader& r);
};

class Candidates;

// Throws std::invalid_argument, prefixed by `who`, unless `s` holds one segment map per
// candidate view, each of that view's resolution (both empty for a view without candidates). A
// bracket without candidates whose view still has segments means fusion.segments was not given
// the candidates; the message says so.
void check_segment_maps(const Candidates& c, const Segments& s, const std::string& who);

}  // namespace iif
