// ipt.true_response — the scene's ground-truth camera response, an oracle for ablations
// -----------------------------------------------------------------------------------------
// The response the scene folder records as truth (crf.npy in the published layout; the
// generator's curve for synthetic scenes), as the monotone piecewise curve the parameter fit
// uses (least-knot fit of the table). It stands wherever a fitted response goes — the surface
// light field, the lighting solve, the fit's initial curve, the evaluation — to measure what
// the response estimate costs (docs/inverse-rendering.md). HDR input, or a scene without a true
// response, is a NodeError: there is nothing to stand in.
//
// Parameters
//   intervals  pieces of the monotone curve per channel (32, as ipt.parameter_fit)
// Metrics: table_l2 (crf_l2, render/crf.h, of the curve against the true table: what eval.render_metrics reports).
#include "render/crf.h"
#include "iif/param_binding.h"
#include "iif/registry.h"
#include "ipt/camera_response.h"
#include "ipt/values.h"
#include "scene/scene.h"

namespace iif::ipt {
namespace {

struct TrueResponseOptions {
  int intervals = 32;  // as ipt.parameter_fit's curve
};

// Each parameter once (iif/param_binding.h): its default is the field's.
const ParamBinder<TrueResponseOptions>& true_response_params() {
  static const auto params = ParamBinder<TrueResponseOptions>().param_int(
      "intervals", &TrueResponseOptions::intervals, 2, 1024, "pieces of the monotone response per channel");
  return params;
}

NodeDef make_true_response_node() {
  NodeSchema s("ipt.true_response", 1, "oracle: the scene's ground-truth camera response (LDR scenes with a true crf)");
  s.input("scene", "Scene", "an LDR scene whose folder records its true response")
      .output("camera_response", "CameraResponse", "the true response as a monotone curve (source \"truth\")");
  true_response_params().declare(s);
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    auto scene = ctx.require<Scene>("scene");
    if (!scene->ldr) throw NodeError("scene input is HDR: it has no camera response to stand in (connect this node only for LDR scenes)");
    if (scene->truth_crf.empty()) throw NodeError("scene has no true camera response (crf.npy in the scene folder): nothing to stand in");
    MonotoneCrf crf = MonotoneCrf::from_table(scene->truth_crf, true_response_params().fill(ctx).intervals);
    // How closely the curve follows the table: the evaluation's crf_l2 of a perfect fit.
    ctx.metric("table_l2", crf_l2(crf.table(), scene->truth_crf));
    ctx.output("camera_response", std::make_shared<CameraResponse>(std::move(crf), true, "truth"));
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_true_response_node);
}  // namespace iif::ipt
