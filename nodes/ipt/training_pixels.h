// Which pixels the lighting solve, the transport cache and the parameter fit work on: the valid
// pixel-centre hits of every view, on a regular grid of stride s (s x s subsampling keeps a
// grid, so an image-space denoiser still finds neighbours). s = max(stride, ceil(sqrt(N / max)))
// where N counts the valid hits: `max_pixels` caps the work at demo scale (documented in
// docs/inverse-rendering.md); 0 means no cap.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "render/gbuffer.h"

namespace iif::ipt {

struct TrainingPixel {
  uint32_t view = 0;
  uint16_t x = 0, y = 0;
};

struct PixelSelection {
  int stride = 1;
  size_t valid_hits = 0;  // before subsampling
  std::vector<TrainingPixel> pixels;  // view-major, then row-major
};

// Whether view v is on under view_enabled (optional, one flag per view; null, or views past its
// end, count as on): the one reading of such flags for every pixel selection of the fit and the
// refinement.
bool view_on(const std::vector<uint8_t>* view_enabled, size_t v);

// The valid pixel-centre hits of the views (view_on): views switched off contribute nothing.
size_t count_valid_hits(const GBuffers& gbuffers, const std::vector<uint8_t>* view_enabled = nullptr);

// view_enabled as for count_valid_hits.
PixelSelection select_training_pixels(const GBuffers& gbuffers, int stride, size_t max_pixels,
                                      const std::vector<uint8_t>* view_enabled = nullptr);

}  // namespace iif::ipt
