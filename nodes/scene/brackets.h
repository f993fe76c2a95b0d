// Exposure brackets among a scene's LDR views (docs/method.md §6.7): short frames, taken to read
// the lights below the clip, which say almost nothing about the surfaces (a lit wall reads a byte
// or two). Every stage that reads surfaces leaves them out: the fusion (fusion.import_candidates
// reads no candidates for them, fusion.segments gives them no segments) and the inverse
// rendering's surface stages (ipt/brackets.h, which also turns their light pixels into readings).
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "scene/scene.h"

namespace iif {

// LDR views at least this factor (3 stops) under the scene's median exposure are brackets. No
// view of the family's plain LDR scenes is (office's darkest is at 0.25 of its median).
constexpr float kBracketRatio = 8.0f;

// The upper median of `values` (the element at index size/2 once sorted; 1 for none): the one
// median every exposure ratio is taken against (here and scene/exif_exposure.h).
double upper_median(std::vector<double> values);

// The median exposure of the scene's views (upper_median; 1 for none).
float median_exposure(const Scene& scene);

// Whether view v is a bracket of a scene whose median exposure is `median`. HDR input has none.
bool is_bracket(const Scene& scene, size_t v, float median);

// One flag per view, 1 where the view is a bracket; empty when the scene has none.
std::vector<uint8_t> bracket_views(const Scene& scene);

}  // namespace iif
