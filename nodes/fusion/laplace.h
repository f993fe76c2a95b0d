// The per-view Laplace reference maps of docs/method.md §4: for every pixel of every view, the
// reference distribution (mixture mean μ_ref, lower-median absolute deviation b_ref) of its
// segment's transformed candidates. Output of `fusion.laplace_fit`; its mean is the "parametric
// model only" baseline. The per-pixel math is fusion/laplace_kernel.h, shared with the NGP trainer.
#pragma once
#include <cstddef>

#include "fusion/alignment.h"
#include "fusion/candidates.h"
#include "fusion/laplace_kernel.h"
#include "fusion/material_maps.h"
#include "fusion/segments.h"

namespace iif {

// The transformed candidates of one pixel of segment s, into out [K][5] (decoded from 8 bits,
// then transform_candidates()). Any K.
void transformed_candidates(const Candidates& c, const Alignment& a, size_t view, int x, int y, int segment,
                            float* out);

// Reference distributions for every pixel of every view: albedo/roughness/metallic hold μ_ref,
// the *_scale images b_ref; background (segment -1) is 0. The temperature is floored at
// kMinTemperature. Any K. Multithreaded over rows; each pixel is computed alone, so the result
// does not depend on the thread count.
MaterialMaps laplace_reference_maps(const Candidates& c, const Segments& s, const Alignment& a, float temperature);

}  // namespace iif
