// The lighting pipeline of ipt.lighting (docs/method.md §6), as a plain function: detection ->
// transport -> solve -> prune -> grow -> second round -> residual report. The node file reads
// its parameters into LightingPipelineOptions and publishes the LightingResult; unit tests call
// solve_lighting directly on a small scene.
//
// The pieces it composes: ipt/emitter_detection.h (observe, detect, grow), ipt/emitter_columns.h
// (the unknowns: seen triangles, never-observed pieces, one per object when detection flags most
// of the scene), ipt/emitter_reflection.h and ipt/lighting_solve.h (transport, linear / iterative
// solve, dim prune, residuals). What each option does is documented with the node's parameters
// (ipt/lighting_node.cpp).
#pragma once
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "fusion/material_field.h"
#include "ipt/camera_response.h"
#include "ipt/emitter_detection.h"
#include "ipt/surface_light_field.h"
#include "ipt/values.h"
#include "render/gbuffer.h"
#include "scene/scene.h"

namespace iif::ipt {

enum class LightingMethod { Linear, Iterative };
const char* to_string(LightingMethod m);  // "linear", "iterative" (the node's enum values)

// Defaults are the node's parameter defaults: ipt.lighting declares its parameters from these
// fields (iif/param_binding.h), so they are written here only.
struct LightingPipelineOptions {
  LightingMethod method = LightingMethod::Linear;
  int spp = 128;                 // one-bounce samples per training pixel
  int reflection_samples = 256;  // cosine rays per emitter triangle and side; 0 = Le only
  bool model_unseen = true;      // indirect rays on surfaces no view saw: diffuse model (build_transport), not 0
  double object_smoothing = 0;   // linear method (LightingOptions::group_smoothing)
  DetectionOptions detection{0.99f, 1.0f, 1, 0.5f};
  bool grow_unobserved = true;
  bool unobserved_emitters = true;  // linear method only (its sparsity prior)
  double unobserved_sparsity = 0.01;
  int unobserved_pieces = 4;
  size_t max_emitter_unknowns = 2048;
  double max_emitter_pixel_fraction = 0.5;
  double solve_seconds = 120;  // all linear solves together; 0 = no limit
  double unexplained_threshold = 0.3;
  float prune_fraction = 0.05f;
  int iterations = 300;        // iterative method
  double learning_rate = 0.05;
  size_t max_pixels = 65536;   // training pixels (ipt/training_pixels.h); 0 = all
  int pixel_stride = 1;
  bool compare = false;        // also run both methods: metrics <method>_loss / _seconds
  uint64_t seed = 0;           // the transport's and the reflection estimate's samples
  // Optional hooks: progress with a message, and a cancellation check that throws to abort.
  std::function<void(double, const std::string&)> progress;
  std::function<void()> check_cancelled;
};

struct LightingMessage {
  enum class Level { Info, Warning } level = Level::Info;
  std::string text;
};

// Everything the node publishes, so that it only forwards it.
struct LightingResult {
  std::shared_ptr<EmitterSet> emitters = std::make_shared<EmitterSet>();
  // By metric name (emitters_detected, loss, residual.<object>, ...; the node's list). The
  // seconds_* and <method>_seconds entries are wall-clock times, the rest depend on the inputs only.
  std::map<std::string, double> metrics;
  std::vector<LightingMessage> log;  // infos and warnings, in the order they arose
  std::string skipped;               // non-empty: nothing was solved, and why (no emitter candidate)
  std::vector<std::string> warnings() const;  // the log's warnings only
};

// crf: the response the LDR pixels are read through (identity for HDR; scene.ldr decides).
// materials: the frozen base materials of the shading points and of the emitters' reflection.
LightingResult solve_lighting(const Scene& scene, const GBuffers& gbuffers, const SurfaceLightField& slf,
                              const MaterialField& materials, const MonotoneCrf& crf,
                              const LightingPipelineOptions& options);

}  // namespace iif::ipt
