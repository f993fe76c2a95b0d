// The camera response from the views' exposures (docs/inverse-rendering.md, "The response from
// the exposures").
//
// A surface point seen by views at exposures e_v reads pixels p_v = f(e_v X) + noise, f the
// response and X the point's radiance, as long as the surface looks the same from every view
// (diffuse) and no reading is clipped or in the noise: the classic radiometric calibration from
// differently exposed images (Debevec & Malik 1997). The lighting solve and the fit cannot tell
// the response from the emitters' colour when every emitter pixel is saturated
// (docs/inverse-rendering.md, "The fitted response's colour"); these correspondences can,
// wherever the views' exposures differ.
//
// Fitted in the pixel domain, where the noise is (8-bit steps, render noise): f as a piecewise-
// linear curve on knots uniform in ln x over [ln x_min, 0] together with every point's ln X, by
// joint Levenberg-Marquardt (the radiances eliminated per point, a Schur complement, so a step
// is a knots x knots solve), Huber weights, a smoothness prior on the second differences of ln f
// over ln x (0 for a power law: where the data are thin the curve continues as one), the gauge
// f(1) = 1 (the MonotoneCrf's); from the x^(1/2.2) guess; then fitted by MonotoneCrf::from_table.
// Measured and dropped: the log-domain form ln f^-1(p_a) - ln f^-1(p_b) = ln(e_a / e_b), linear
// but with the noise in its regressor (it flattened the curve: worse than the guess on the tune
// scenes), and alternating f and the radiances (too slow along the scale direction).
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "fusion/material_field.h"
#include "ipt/camera_response.h"
#include "render/gbuffer.h"
#include "scene/scene.h"

namespace iif::ipt {

// One surface point's readings in the views that see it, with their ln exposures.
struct ExposureGroup {
  std::vector<Vec3f> pixels;
  std::vector<float> log_exposure;
};

struct ExposureResponseOptions {
  int knots = 24;            // knots of f over ln x in [ln x_min, 0]
  float x_min = 1e-3f;       // below: f continues linearly to f(0) = 0
  float dark = 0.03f;        // readings below are noise
  double smoothness = 0.3;   // weight of the second differences of ln f, x the data weight per knot
  int iterations = 30;       // Levenberg-Marquardt steps (Huber weights after the third)
  int pixel_stride = 3;      // pixels of each view on a grid of this stride
  int partners = 4;          // other views each pixel is matched in
  float min_log_spread = 0.1f;  // max - min of ln e over the views below which nothing is determined
  float max_distance = 0.01f;   // of the scene's extent: the partner's hit must be this close
  float min_roughness = 0.4f;   // with materials: only points at least this rough ...
  float max_metallic = 0.2f;    // ... and at most this metallic (view-independent enough)
  size_t min_readings = 4000;   // per channel, in groups with two exposures at least, else undetermined
  uint64_t seed = 0;
};

struct ExposureResponse {
  MonotoneCrf crf;
  bool determined = false;
  std::string why;                 // when not determined
  std::array<size_t, 3> readings{};  // used per channel
  double log_exposure_spread = 0;  // max - min of ln e
  std::array<double, 3> residual_rms{};  // of the pixel values at the end
};

// The correspondences of a scene's views (LDR images, exposures, pixel-centre G-buffers): each
// sampled pixel with its readings in up to `partners` other views; `materials` (optional) keeps
// only rough non-metallic points.
std::vector<ExposureGroup> exposure_groups(const Scene& scene, const GBuffers& gbuffers, const MaterialField* materials,
                                         const ExposureResponseOptions& options);

// max - min over the views of ln(exposure) (an unset exposure counts as 1); 0 without views.
double log_exposure_spread(const Scene& scene);

// The response from the groups (determined = false with the reason when too few correspondences
// or too little exposure spread; crf is then the x^(1/2.2) guess).
ExposureResponse solve_exposure_response(const std::vector<ExposureGroup>& groups, double log_exposure_spread,
                                         const ExposureResponseOptions& options, int intervals = 32);

}  // namespace iif::ipt
