// Lighting solve (docs/method.md §6.3–6.5): per-emitter-triangle RGB emission with the materials
// frozen.
//
// Each training pixel is rendered with one bounce: next-event estimation on the emitter
// triangles + BRDF sampling, power-heuristic MIS; a BRDF ray that hits a non-emitter returns the
// surface light field and stops. The rendered radiance is linear in the emission, so the renderer
// records it as a sparse transport matrix, L_p = sum_e T_pe * Le_e + indirect_p (per channel),
// and the emission is then found either
//   - "linear": non-negative least squares in radiance space, each residual weighted by
//     (exposure * CRF'(exposure * L))^2 at the previous pass's prediction L (iteratively
//     re-weighted Gauss-Newton on the LDR MSE); clamped pixels are an active set that binds,
//     with the clamp as target, while its prediction is below the clamp; a tiny ridge picks the minimum-norm split
//     between triangles the data cannot tell apart (the two halves of one quad light);
//   - "iterative": Adam on the published clamped LDR loss MSE(clamp(CRF(L), 0, 0.9),
//     clamp(LDR, 0, 0.9)) with Le = max(theta, 0), the transport held fixed.
// Emitter sampling is proportional to area (power x area needs the unknown power; with the
// transport precomputed the choice only changes the noise).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "ipt/camera_response.h"
#include "ipt/emitter_geometry.h"
#include "fusion/material_field.h"
#include "ipt/emitter_reflection.h"
#include "ipt/surface_light_field.h"
#include "render/brdf.h"
#include "render/ray_scene.h"

namespace iif::ipt {

struct ShadingPoint {
  Vec3f position, normal, wo;  // normal faces the camera, wo points to the camera
  BrdfParams brdf;
  int32_t prim = -1;
  Vec3f observed;       // LDR pixel in [0, 1], or HDR radiance
  float exposure = 1;
  // > 0: a bracket's reading of an emitter (ipt/brackets.h): its row counts only where its own
  // triangle is an emitter of the transport (else it is left out), with this factor on its weight.
  float reading_weight = 0;
};

struct TransportMatrix {
  size_t emitters = 0;
  std::vector<int32_t> emitter_object;  // per column: the object its triangle belongs to (-1: none)
  std::vector<uint64_t> row_ptr{0};
  std::vector<uint32_t> col;  // within a row, each column once (build_transport and merge_columns sum repeats)
  std::vector<Vec3f> val;
  std::vector<Vec3f> indirect;
  std::vector<uint8_t> sees_emitter;  // per row: the pixel's own triangle is an emitter (row {e: 1})
  // BRDF rays of build_transport that hit a non-emitter, and those of them whose surface no view
  // saw (the SLF returns 0 there: indirect light the solve cannot count, which it can only
  // explain as brighter emitters).
  size_t indirect_rays = 0, indirect_unseen_rays = 0;
  bool unseen_modelled = false;  // those rays carry the diffuse model (build_transport) rather than 0
  size_t rows() const { return indirect.size(); }
  Vec3f radiance(size_t p, const std::vector<Vec3f>& le) const;
};

// A pixel whose own triangle is an emitter gets the row {e: 1} (it sees Le directly). With
// `reflection`, every emitter a sample reaches also carries its reflected light (the SLF part into
// `indirect`, the part reflected from other emitters into their columns).
//
// With `unseen_materials`, a BRDF ray that hits a non-emitter where the SLF has no reading (a
// surface no view saw: most of a room's ceiling when the cameras look level, the far side of a
// large wall triangle) no longer returns 0 there. That 0 is light the solve cannot count, and it
// made up for it with brighter emitters (14 % of the indirect rays on the studio room, ×1.5 on
// its ceiling panel). The hit's outgoing light is modelled instead as a diffuse reflection,
// kd = albedo (1 - metallic) of `unseen_materials` there: one NEE sample and one cosine ray,
// power-heuristic MIS, the emitters it reaches entering the row (still linear in Le), a
// non-emitter the SLF value (0 again where that is unseen too: one extra bounce, no more).
TransportMatrix build_transport(const RayScene& rays, const EmitterGeometry& emitters, const SurfaceLightField& slf,
                                const std::vector<ShadingPoint>& points, int spp, uint64_t seed,
                                const EmitterReflection* reflection = nullptr,
                                const MaterialField* unseen_materials = nullptr);

struct LightingOptions {
  bool ldr = true;
  MonotoneCrf crf = MonotoneCrf::gamma(2.2f);
  float clamp = 0.9f;
  double ridge = 1e-4;      // relative to the mean diagonal of the normal matrix
  // Pulls the emitters of one object (T.emitter_object) toward their object's mean with weight
  // group_smoothing x the mean diagonal: the mean is free, only the spread between its
  // triangles is charged (linear method).
  double group_smoothing = 0;
  int iterations = 300;     // iterative method
  double learning_rate = 0.05;  // Adam, relative to the scale of the initial emission
  // Sparsity prior (linear method) on the columns flagged in `penalised` (one flag per column;
  // empty = none): the never-observed surfaces of ipt/emitter_columns.h. The objective gains
  // kappa * sqrt(A_gg * E) * x_g per channel, where A_gg is the column's weighted squared transport
  // and E the weighted energy of the data left after the indirect light (sum w (y - indirect)^2):
  // at the optimum a penalised column stays at 0 unless emitting from it alone would lower the
  // weighted squared residual by more than kappa^2 of E (its KKT condition, normalised). kappa =
  // sqrt(sparsity). Scale-free: it does not depend on exposure, units or pixel count. E, and the
  // mean diagonal of the ridge and the smoothing, are the image rows' only: a bracket's readings
  // (ShadingPoint::reading_weight) measure the lights and would outweigh the images there. The
  // smoothing of a light the readings read is at their scale instead (its unread triangles follow).
  std::vector<uint8_t> penalised;
  double sparsity = 0;
  // Bounds of each NNLS (ipt/nnls.h): sweeps, and wall-clock seconds for the whole solve_linear
  // call (0 = no limit), shared by its channels and active-set passes.
  int max_sweeps = 20000;
  double max_seconds = 0;
};

// What solve_linear did: whether every NNLS reached its tolerance, and whether the time ran out.
struct SolveStats {
  bool converged = true;
  bool timed_out = false;
  int nnls_calls = 0;
  long sweeps = 0;
};

// The published loss (LDR) or the radiance MSE (HDR), mean over pixels and channels.
double lighting_loss(const TransportMatrix& T, const std::vector<ShadingPoint>& points, const std::vector<Vec3f>& le,
                     const LightingOptions& o);
// active: one flag per emitter; inactive emitters stay at 0.
std::vector<Vec3f> solve_linear(const TransportMatrix& T, const std::vector<ShadingPoint>& points,
                                const LightingOptions& o, const std::vector<uint8_t>& active,
                                SolveStats* stats = nullptr);
std::vector<Vec3f> solve_iterative(const TransportMatrix& T, const std::vector<ShadingPoint>& points,
                                   const LightingOptions& o, const std::vector<uint8_t>& active,
                                   std::vector<Vec3f> init, std::vector<double>* loss_curve = nullptr);

// The linear solve with the sparsity prior, then relaxed (the relaxed lasso): the penalised
// columns the prior kept at 0 are switched off in `active` (their count returned), and the rest
// are solved again without the prior, so an emitter the prior let through gets the emission the
// data asks for rather than a shrunken one. Without penalised columns: solve_linear.
std::vector<Vec3f> solve_linear_relaxed(const TransportMatrix& T, const std::vector<ShadingPoint>& points,
                                        const LightingOptions& o, std::vector<uint8_t>& active,
                                        size_t* switched_off = nullptr, SolveStats* stats = nullptr);

// The lighting node's dim prune: an active seen candidate (column_group[e] < 0) is switched off
// when its brightest channel is below `fraction` of the strongest seen candidate's (highlights
// that got a little emission). Never-observed pieces (column_group >= 0) are left to the sparsity
// prior, and they do not set the scale: a small hidden piece needs a radiance orders of magnitude
// above a seen panel's for the same power, and as the reference it pruned every seen light (the
// tiny Cycles room lost its ceiling light that way, to one 15 cm^2 triangle under a gold ball).
// Returns how many it switched off.
size_t prune_dim_emitters(const std::vector<Vec3f>& le, const std::vector<int32_t>& column_group, float fraction,
                          std::vector<uint8_t>& active);

// Per emitter, the summed squared transport (0 = no pixel constrains it: "no signal").
std::vector<double> emitter_signal(const TransportMatrix& T);

// T with its columns merged: column e of T adds into column column_of[e] of the result (several
// triangles sharing one unknown emission: an object's never-observed surface, or every detected
// triangle of an object when detection flags most of the scene). emitter_object of the result:
// column_object (one per new column).
TransportMatrix merge_columns(const TransportMatrix& T, const std::vector<uint32_t>& column_of,
                              const std::vector<int32_t>& column_object);

// How well the solved lighting explains the training pixels, per object: sqrt(sum d^2 / sum y^2)
// over the pixels on the object's triangles and the channels, with d and y in the loss's space
// (LDR: clamped CRF(prediction) - clamped pixel; HDR: radiance). object_of_point: the object of
// each shading point (-1: skipped). Index: object id; objects without pixels get -1.
std::vector<double> relative_residual_by_object(const TransportMatrix& T, const std::vector<ShadingPoint>& points,
                                                const std::vector<Vec3f>& le, const LightingOptions& o,
                                                const std::vector<int32_t>& object_of_point, size_t objects);

}  // namespace iif::ipt
