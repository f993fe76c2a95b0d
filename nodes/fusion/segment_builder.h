// Building Segments (docs/method.md §1.1: s = (view, object)) from per-pixel object ids.
#pragma once
#include <cstdint>
#include <vector>

#include "fusion/segments.h"
#include "render/gbuffer.h"
#include "scene/scene.h"

namespace iif {

// Per-pixel object id of a view: View::object_index when the scene has one (segmentation maps),
// else the G-buffer's. With one sample per pixel that is the pixel-centre hit; with several
// (jittered) samples, the most frequent object among them (ties: the smaller id; all misses: -1).
std::vector<int32_t> pixel_objects(const View& view, const GBuffer* gbuffer);

// Segments in view-major, object-ascending order; pixels with object < 0 are background (-1).
Segments build_segments(const std::vector<std::vector<int32_t>>& objects_per_view);

}  // namespace iif
