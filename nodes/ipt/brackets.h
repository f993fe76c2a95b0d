// Exposure brackets among LDR views (docs/method.md §6.7): short frames whose job is to read the
// lights below the clip.
//
// A bracket is an LDR view kBracketRatio (3 stops) or more under the scene's median exposure. Its
// lit surfaces read a byte or two of quantised radiance and its lights read below the clip, so
// the inverse rendering uses it for the lights only:
//  - the surface light field, the transport cache, the parameter fit and the albedo refinement
//    read the normal views (normal_views) and leave the brackets out;
//  - the lighting solve takes a bracket's interior pixels of a detected emitter (emitter_readings)
//    as measurements of that emitter's radiance, weighed as read at the median exposure
//    (reading_weight), and none of its other pixels.
// HDR input has no brackets: every view is normal.
#pragma once
#include <cstdint>
#include <vector>

#include "ipt/training_pixels.h"
#include "render/gbuffer.h"
#include "scene/brackets.h"
#include "scene/scene.h"

namespace iif::ipt {

// Which views are brackets: scene/brackets.h (kBracketRatio, median_exposure, is_bracket).

// One flag per view, 1 where the view is not a bracket: the view_enabled flags of
// select_training_pixels for every stage that reads surfaces. Empty when the scene has no
// bracket (every view on).
std::vector<uint8_t> normal_views(const Scene& scene);

// `flags` (view_enabled, may be empty = all on) with the brackets switched off as well.
std::vector<uint8_t> without_brackets(const Scene& scene, std::vector<uint8_t> flags);

// The brackets' pixels that read an emitter: the pixel-centre hit and those of the pixels within
// `margin` (a (2 margin + 1)^2 block, inside the image) are triangles flagged in `emitter` (one
// flag per mesh triangle), so the pixel's footprint lies on the light (an edge pixel also
// averages what is next to the light and reads less than its radiance). On the grid of `stride`
// that select_training_pixels uses, so that a reading stands for as many pixels as a normal
// view's pixel does. View-major, row-major; valid_hits counts the brackets' pixel-centre hits on
// the flagged triangles at least `margin` from the image border. Empty for HDR input.
PixelSelection emitter_readings(const Scene& scene, const GBuffers& gbuffers, const std::vector<uint8_t>& emitter,
                                int stride, int margin = 1);

// The weight factor of a bracket's reading at exposure `exposure` in the lighting solve: its
// residual counts as the same radiance error read at the median exposure would, (median /
// exposure)^2 times its own LDR weight. Weighed by its own (exposure CRF')^2 alone, a frame six
// stops short counts thousands of times less per pixel than the lit surfaces of the normal
// views, whose prior albedo carries the lights' colour, and the measurement is lost among them
// (docs/results.md, "Short frames among the LDR ones").
float reading_weight(float median, float exposure);

}  // namespace iif::ipt
