// ipt.exposure_response — the camera response from the views' different exposures
// -----------------------------------------------------------------------------------------
// Pixel-centre hits of each view are matched in a few other views (the partner pixel and its
// neighbours on the same surface, no depth edge; with `materials`, only rough non-metallic
// points); the unclipped readings p_v of one point at exposures e_v are f(e_v X), one unknown
// radiance X per point. Solved per channel in the pixel domain by joint Levenberg-Marquardt over
// the curve and the radiances, with a power-law smoothness prior and the gauge f(1) = 1
// (ipt/exposure_response.h). Connected to an inverse pass's camera_response, that pass reads the
// LDR through it and its fit holds it (ipt.parameter_fit's hold_measured_response), in place of
// the x^(1/2.2) guess. graphs/iif.json connects it with `only_with_brackets` (node `exposures`),
// so that it decides only for captures with exposure brackets (ipt/brackets.h), whose readings
// of the lights it converts; otherwise it outputs the guess (measured on the tune scenes: without
// brackets the demo's materials got worse with the exposures' response; with brackets both tune
// scenes gained). v2: only_with_brackets.
// docs/inverse-rendering.md, "The response from the exposures".
//
// When the views' exposures barely differ, or too few correspondences survive, the response is
// not determined: the node outputs the x^(1/gamma) guess and warns why. With `only_with_brackets`
// a capture without brackets is a normal one: the guess, with an info line. HDR input: the
// identity (nothing reads it).
// Parameters: docs/nodes.md; defaults are ExposureResponseOptions'. Metrics: determined (0/1),
//   readings_r/g/b, log_exposure_spread, residual_rms (mean over channels, of the pixel values), and with a
//   true response in the scene folder (evaluation only) truth_crf_l2 and guess_crf_l2.
#include <cmath>

#include "iif/param_binding.h"
#include "iif/registry.h"
#include "ipt/brackets.h"
#include "ipt/exposure_response.h"
#include "ipt/node_common.h"
#include "render/crf.h"

namespace iif::ipt {
namespace {

struct ExposureResponseNodeOptions {
  ExposureResponseOptions solve;
  int intervals = 32;
  double gamma = 2.2;
  bool only_with_brackets = false;
};

const ParamBinder<ExposureResponseNodeOptions>& exposure_response_params() {
  using O = ExposureResponseNodeOptions;
  using S = ExposureResponseOptions;
  static const auto params =
      ParamBinder<O>()
          .param_float("smoothness", field_path(&O::solve, &S::smoothness), 0, 1e6,
                       "weight of the second differences of ln f over ln x (a power-law prior), x the data per knot")
          .param_int("knots", field_path(&O::solve, &S::knots), 3, 1024, "knots of f, uniform in ln x over [10^-3, 1]")
          .param_int("pixel_stride", field_path(&O::solve, &S::pixel_stride), 1, 64, "pixels of each view on a grid of this stride")
          .param_int("partners", field_path(&O::solve, &S::partners), 1, 64, "other views each pixel is matched in")
          .param_float("min_log_spread", field_path(&O::solve, &S::min_log_spread), 0, 10,
                       "ln(max exposure / min exposure) below which the response is left undetermined")
          .param_float("min_roughness", field_path(&O::solve, &S::min_roughness), 0, 1, "with materials: points at least this rough")
          .param_float("max_metallic", field_path(&O::solve, &S::max_metallic), 0, 1, "with materials: points at most this metallic")
          .param_int("intervals", &O::intervals, 2, 1024, "pieces of the monotone response per channel (as ipt.parameter_fit's)")
          .param_float("gamma", &O::gamma, 0.5, 5.0, "the guess x^(1/gamma) output when the exposures determine nothing")
          .param_bool("only_with_brackets", &O::only_with_brackets,
                      "decide only for a capture with exposure brackets (a view 3 stops or more under the median "
                      "exposure, ipt/brackets.h); else output the guess, as a normal capture");
  return params;
}

NodeDef make_exposure_response_node() {
  NodeSchema s("ipt.exposure_response", 2, "the camera response from correspondences between differently exposed views");
  s.input("scene", "Scene", "LDR views with their exposures")
      .input("gbuffers", "GBuffers", "pixel-centre hits (render.gbuffer, spp 1)")
      .optional_input("materials", "MaterialField", "the fused field: keeps only rough, non-metallic points")
      .output("camera_response", "CameraResponse", "source \"exposures\" (or the guess, when undetermined)");
  exposure_response_params().declare(s);
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    auto scene = ctx.require<Scene>("scene");
    const ExposureResponseNodeOptions p = exposure_response_params().fill(ctx);
    if (!scene->ldr) {
      ctx.info("HDR input: no camera response to estimate (identity)");
      ctx.output("camera_response", std::make_shared<CameraResponse>(MonotoneCrf(p.intervals), false, "identity (HDR)"));
      return;
    }
    const MonotoneCrf guess = MonotoneCrf::gamma(float(p.gamma), p.intervals);
    const std::string stands_in = ": the x^(1/" + std::to_string(p.gamma) + ") guess stands in";
    auto output_guess = [&] { ctx.output("camera_response", std::make_shared<CameraResponse>(guess, false, "gamma guess")); };
    const double spread = log_exposure_spread(*scene);
    if (p.only_with_brackets && normal_views(*scene).empty()) {
      ctx.info("no exposure bracket among the views (none 3 stops or more under the median exposure)" + stands_in +
               " (only_with_brackets)");
      ctx.metric("determined", 0.0);
      ctx.metric("log_exposure_spread", spread);
      output_guess();
      return;
    }
    auto g = ctx.require<GBuffers>("gbuffers");
    check_gbuffers(*scene, *g, ctx);
    auto materials = ctx.input_as<MaterialField>("materials");
    ExposureResponseOptions o = p.solve;
    o.seed = ctx.seed();
    ctx.progress(0.1, "matching pixels between differently exposed views");
    const auto groups = exposure_groups(*scene, *g, materials.get(), o);
    ExposureResponse r = solve_exposure_response(groups, spread, o, p.intervals);
    ctx.metric("determined", r.determined ? 1.0 : 0.0);
    ctx.metric("readings_r", double(r.readings[0]));
    ctx.metric("readings_g", double(r.readings[1]));
    ctx.metric("readings_b", double(r.readings[2]));
    ctx.metric("log_exposure_spread", spread);
    ctx.metric("residual_rms", (r.residual_rms[0] + r.residual_rms[1] + r.residual_rms[2]) / 3);
    if (!scene->truth_crf.empty()) {  // evaluation only: how far the estimate and the guess are from the truth
      ctx.metric("truth_crf_l2", crf_l2((r.determined ? r.crf : guess).table(), scene->truth_crf));
      ctx.metric("guess_crf_l2", crf_l2(guess.table(), scene->truth_crf));
    }
    if (!r.determined) {
      ctx.warn("the camera response is not determined by the exposures (" + r.why + ")" + stands_in);
      output_guess();
      return;
    }
    ctx.output("camera_response", std::make_shared<CameraResponse>(std::move(r.crf), true, kExposuresSource));
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_exposure_response_node);
}  // namespace iif::ipt
