// Lighting solve (METHOD §5): per-emitter-triangle RGB emission with the materials frozen.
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
};

struct TransportMatrix {
  size_t emitters = 0;
  std::vector<int32_t> emitter_object;  // per column: the object its triangle belongs to (-1: none)
  std::vector<uint64_t> row_ptr{0};
  std::vector<uint32_t> col;
  std::vector<Vec3f> val;
  std::vector<Vec3f> indirect;
  size_t rows() const { return indirect.size(); }
  Vec3f radiance(size_t p, const std::vector<Vec3f>& le) const;
};

// A pixel whose own triangle is an emitter gets the row {e: 1} (it sees Le directly). With
// `reflection`, every emitter a sample reaches also carries its reflected light (the SLF part into
// `indirect`, the part reflected from other emitters into their columns).
TransportMatrix build_transport(const RayScene& rays, const EmitterGeometry& emitters, const SurfaceLightField& slf,
                                const std::vector<ShadingPoint>& points, int spp, uint64_t seed,
                                const EmitterReflection* reflection = nullptr);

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
};

// The published loss (LDR) or the radiance MSE (HDR), mean over pixels and channels.
double lighting_loss(const TransportMatrix& T, const std::vector<ShadingPoint>& points, const std::vector<Vec3f>& le,
                     const LightingOptions& o);
// active: one flag per emitter; inactive emitters stay at 0.
std::vector<Vec3f> solve_linear(const TransportMatrix& T, const std::vector<ShadingPoint>& points,
                                const LightingOptions& o, const std::vector<uint8_t>& active);
std::vector<Vec3f> solve_iterative(const TransportMatrix& T, const std::vector<ShadingPoint>& points,
                                   const LightingOptions& o, const std::vector<uint8_t>& active,
                                   std::vector<Vec3f> init, std::vector<double>* loss_curve = nullptr);

// Per emitter, the summed squared transport (0 = no pixel constrains it: "no signal").
std::vector<double> emitter_signal(const TransportMatrix& T);

}  // namespace iif::ipt
