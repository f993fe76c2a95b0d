// Per-cell albedo refinement under the fitted lighting (issue 13; the optional stage after the
// parameter fit). The cache model of the fit is linear in the albedo a:
//   kd = a (1 - m), ks = 0.04 (1 - m) + a m
//   L  = kd D + ks S0(r) + S1(r) = a K + S,   K = (1 - m) D + m S0(r),  S = 0.04 (1 - m) S0(r) + S1(r)
// (metallic included exactly: the albedo enters F0 linearly). For each surface cell and channel
// one additive correction d of the input field's albedo is fitted to the pixels that see the cell:
//   F(d) = sum_i (clamp(pred_i(d), 0, c) - clamp(I_i, 0, c))^2 + lambda * mean_i(J_i^2) * d^2
//   pred_i(d) = CRF(clip(e_i L_i(d), 0, 1)),  L_i(d) = clamp(a_i + d, 0, 1) K_i + S_i
// (HDR: pred = e L, no clip, no CRF, no clamp of pred), i.e. the fit's own clamped LDR loss, linearised by
// Gauss-Newton through the fitted response (each step is the closed-form weighted least squares of
// the linearised problem; it is exact in one step for HDR input). J_i = dpred_i/dd at d = 0, so
// the regulariser counts the input (fused + fitted) value as `lambda` observations of the cell:
// cells seen by few pixels move little, cells seen by many follow their data. Cells with fewer
// than `min_observations` pixels that carry a gradient keep the input value (d = 0).
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/math.h"
#include "ipt/camera_response.h"

namespace iif::ipt {

// One pixel's view of a cell: what the rendering of that pixel looks like as a function of the
// cell's albedo.
struct RefineObservation {
  uint64_t cell = 0;  // the surface cell the pixel's hit falls into (RefinedAlbedoField::cell_key)
  Vec3f albedo;       // the input field's albedo at the hit
  Vec3f coef;         // K: dL/da
  Vec3f rest;         // S: the part of L that does not depend on a
  Vec3f observed;     // the pixel: LDR in [0, 1] or HDR radiance
  float exposure = 1;
  uint32_t view = 0;  // the pixel's view (the held-out split, ipt/refine_guard.h)
};

struct RefineOptions {
  bool ldr = true;
  float clamp = 0.9f;        // the fit's LDR clamp
  double lambda = 4;         // pseudo-observations of the input value
  size_t min_observations = 4;
  int iterations = 6;        // Gauss-Newton steps (with step halving when F rises)
};

struct RefineResult {
  std::vector<uint64_t> cells;  // sorted; only cells whose correction is non-zero
  std::vector<Vec3f> delta;     // beside cells
  size_t cells_seen = 0;        // cells with at least one observation
  size_t cells_refined = 0;     // cells with enough observations (their correction may still be 0)
  size_t cells_kept = 0;        // too few observations: input value kept
  double mean_abs_change = 0;   // over refined cells and channels
  double loss_before = 0, loss_after = 0;  // data term, mean over observations and channels
};

// obs must be sorted by cell (ties in any fixed order: the result then does not depend on threads).
RefineResult refine_cells(const std::vector<RefineObservation>& obs, const MonotoneCrf& crf, const RefineOptions& o);

// The pieces of one cell's problem, exposed for the tests.
// Prediction of observation `ob` in channel c for correction d, and dpred/dd.
double refine_prediction(const RefineObservation& ob, int c, double d, const MonotoneCrf& crf, const RefineOptions& o,
                         double* dpred_dd = nullptr);
// The regulariser weight lambda * mean_i(J_i^2) (J at d = 0) and the number of observations with J != 0.
double refine_prior_weight(const RefineObservation* obs, size_t n, int c, const MonotoneCrf& crf,
                           const RefineOptions& o, size_t* informative = nullptr);
// F(d) of one cell and channel, and dF/dd.
double refine_objective(const RefineObservation* obs, size_t n, int c, double d, double prior_weight,
                        const MonotoneCrf& crf, const RefineOptions& o, double* grad = nullptr);
// The minimiser of F for one cell and channel (Gauss-Newton from d = 0).
double refine_channel(const RefineObservation* obs, size_t n, int c, double prior_weight, const MonotoneCrf& crf,
                      const RefineOptions& o);

}  // namespace iif::ipt
