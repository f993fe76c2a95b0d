// Parameter fit (docs/method.md §8): low-dimensional inverse rendering with the transport cache.
//
// Trainable: per object o an albedo affine T_o^a = [A | t] (3x4), roughness and metallic affines
// (alpha, beta), applied to the frozen base field means at the training pixels (identity init),
// plus the camera response (MonotoneCrf) for LDR inputs. Rendering needs no rays:
//   a = clamp(A a0 + t, 0, 1), r = clamp(ar r0 + br, 0.02, 1), m = clamp(am m0 + bm, 0, 1)
//   kd = a (1 - m), ks = 0.04 (1 - m) + a m
//   L = kd D + ks S0(r) + S1(r) + Le      (linear interpolation in r between cache levels)
//   LDR_pred = CRF(clip(exposure L, 0, 1))  (HDR: pred = exposure L, no clip, no CRF)
// Loss: mean (clamp(pred, 0, 0.9) - clamp(obs, 0, 0.9))^2 (HDR: plain MSE)
//       + 1e-3 mean|r - 1| + 5e-3 mean|m| + 0.1 sum relu(-dCRF) + 1e-3 mean(w^2)
// where relu(-dCRF) is zero by construction here and w = u - u_init are the CRF parameters'
// departures from their initial curve. Gradients are analytic (tested against finite
// differences). Optimiser: SGD (published: lr 10, 3 epochs, batch 32768, lr x0.2 after epochs 1
// and 2); Adam is available as an option.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "core/math.h"
#include "ipt/camera_response.h"

namespace iif::ipt {

constexpr int kObjectParams = 16;  // A (9, row-major), t (3), ar, br, am, bm
constexpr double kMinRoughness = 0.02;  // the transformed roughness is clamped to [kMinRoughness, 1]

struct FitData {
  std::vector<float> levels;  // roughness of the cache levels, increasing
  size_t objects = 0;
  std::vector<int32_t> object;                  // per pixel, in [0, objects)
  std::vector<Vec3f> albedo;                    // base field means
  std::vector<float> roughness, metallic;
  std::vector<Vec3f> D, Le, observed;
  std::vector<float> exposure;
  std::vector<Vec3f> S0, S1;                    // pixel-major, levels.size() per pixel
  // Optional: the part of D, S0, S1 that came from emitters (the cache's emitter part), for the
  // emitter-colour search (ipt/emitter_tint.h); empty when the cache has none.
  std::vector<Vec3f> D_e, S0_e, S1_e;
  std::vector<uint8_t> object_specular;         // 0: roughness/metallic frozen (diffuse skip)
  std::vector<uint32_t> view;                   // per pixel (optional): the held-out split by view
  size_t size() const { return object.size(); }
};

struct FitParams {
  std::vector<double> object;  // kObjectParams per object
  MonotoneCrf crf;
  static FitParams identity(size_t objects, const MonotoneCrf& crf);
};

struct FitOptions {
  bool ldr = true;
  bool fit_crf = true;
  float clamp = 0.9f;
  double w_roughness = 1e-3, w_metallic = 5e-3, w_monotone = 0.1, w_crf = 1e-3;
  std::string optimizer = "sgd";  // "sgd" | "adam"
  double learning_rate = 10, crf_learning_rate = 10;
  int epochs = 3;
  size_t batch = 32768;
  int steps_per_epoch = 0;  // 0: ceil(pixels / batch)
  double decay = 0.2;       // lr multiplier after each epoch but the last
  uint64_t seed = 0;
};

struct LossParts {
  double data = 0, roughness = 0, metallic = 0, crf = 0;
  double total() const { return data + roughness + metallic + crf; }
};

// Loss on the pixels in batch (indices into data) and, when given, its gradient (sized like params).
LossParts fit_loss(const FitData& data, const FitParams& params, const std::vector<double>& crf_init,
                   const std::vector<uint32_t>& batch, const FitOptions& o, std::vector<double>* grad_object,
                   std::vector<double>* grad_crf);

// Transformed material of one pixel under params.
void apply_object_transform(const double* t, const Vec3f& a0, float r0, float m0, Vec3f& a, float& r, float& m);

struct FitReport {
  std::vector<double> loss_curve;  // per step, total
  LossParts initial, final;
  int steps = 0, skipped_steps = 0;  // skipped: a non-finite gradient
  std::vector<std::string> warnings;  // what the data could not determine
  std::vector<size_t> object_pixels;
};

// Fits on the pixels in `pixels` (indices into data; null: all of them). report.initial/final and
// object_pixels are over the same pixels.
FitParams fit_parameters(const FitData& data, FitParams init, const FitOptions& o, FitReport& report,
                         const std::vector<uint32_t>* pixels = nullptr);

// Checks what the data constrains (objects without pixels, grazing-only objects, roughness or
// metallic without specular signal, CRF ranges with no samples) and returns human-readable warnings.
std::vector<std::string> diagnose_fit(const FitData& data, const FitParams& params, const FitOptions& o,
                                      const std::vector<float>* mean_cos_view = nullptr);

}  // namespace iif::ipt
