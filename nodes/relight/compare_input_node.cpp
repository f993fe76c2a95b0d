// relight.compare_input — rendered frames against the input LDR views (the re-render protocol)
// -------------------------------------------------------------------------------------------
// Each frame ([N, H, W, 3] radiance, rendered from the cameras of `views`) goes through the
// camera response and the view's exposure exactly as eval.render_metrics does with its own
// re-render — crf(clip(exposure L, 0, 1)), 8-bit — and is scored against the input view:
// rgb_ldr_psnr / rgb_ldr_ssim (means over the frames). Fed relight.truth's frames (the
// generator's true materials and emitters) and ipt.true_response, it measures what a perfect
// reconstruction scores at that sample count: the ceiling of rgb_ldr_psnr on a synthetic scene,
// which the input's own Monte-Carlo noise sets (graphs/rerender_floor.json).
// With `frames_b`, a second render of the same views with independent noise (another seed), the
// scores are those of the noise-free render (score_debiased, eval/material_metrics.h: version 5's
// metric of eval.render_metrics); with `frames_b`, `frames_c` and `frames_d`, four independent
// renders of equal samples, they are the jackknife's (eval.render_metrics' default since v6):
// score_render_parts (eval/render_metrics.h). So a ceiling is measured the same way as the
// re-render it bounds.
//
// Inputs: scene (LDR), frames, optional frames_b / frames_c / frames_d, optional crf (default:
// the scene's true response, crf.npy).
// Parameters: views (the renderer's). Metrics: rgb_ldr_psnr, rgb_ldr_ssim.
#include "eval/material_metrics.h"
#include "eval/render_metrics.h"
#include "iif/registry.h"
#include "ipt/values.h"
#include "relight/relight_render.h"

namespace iif {
namespace {

NodeDef make_compare_input() {
  NodeSchema s("relight.compare_input", 2, "LDR PSNR/SSIM of rendered frames against the input views, through a response");
  s.input("scene", "Scene", "an LDR scene: its input views and exposures")
      .input("frames", "Tensor", "[N, H, W, 3] radiance rendered from the cameras of `views` (relight.truth, relight.render)")
      .optional_input("frames_b", "Tensor",
                      "a second [N, H, W, 3] render of the same views with independent noise: debiased scores")
      .optional_input("frames_c", "Tensor", "with frames_d: a third and a fourth such render: the jackknife's scores")
      .optional_input("frames_d", "Tensor", "the fourth render (with frames_b and frames_c)")
      .optional_input("crf", "CameraResponse", "the response to apply; default the scene's true one (crf.npy)")
      .output("metrics", "Json", "rgb_ldr_psnr, rgb_ldr_ssim")
      .param_json("views", nlohmann::json::array({0}), "the views the frames were rendered from (as the renderer's)");
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    auto scene = ctx.require<Scene>("scene");
    auto frames = ctx.require<Tensor>("frames");
    // The independent renders, in order; 1, 2 or 4 of them (score_render_parts).
    std::vector<std::shared_ptr<const Tensor>> renders{frames};
    const auto b = ctx.input_as<Tensor>("frames_b"), c = ctx.input_as<Tensor>("frames_c"),
               d = ctx.input_as<Tensor>("frames_d");
    if ((c || d) && !(b && c && d))
      throw NodeError("connect frames_b alone (two renders) or frames_b, frames_c and frames_d (four)");
    for (const auto& t : {b, c, d})
      if (t) renders.push_back(t);
    auto crf_value = ctx.input_as<ipt::CameraResponse>("crf");
    if (!scene->ldr) throw NodeError("scene input is HDR: there is no LDR input to compare against");
    if (!crf_value && scene->truth_crf.empty())
      throw NodeError("no crf connected and the scene records no true response (crf.npy): nothing maps radiance to LDR");
    const CrfTable crf = crf_value ? crf_value->table(1024) : scene->truth_crf;
    auto views = selected_views(ctx, *scene);
    if (frames->shape.size() != 4 || size_t(frames->shape[0]) != views.size() || frames->shape[3] != 3)
      throw NodeError("frames must be an [" + std::to_string(views.size()) + ", H, W, 3] stack (one per view of `views`)");
    for (size_t r = 1; r < renders.size(); ++r)
      if (renders[r]->shape != frames->shape) throw NodeError("frames_b/c/d must have the shape of frames");
    double psnr = 0, ssim = 0;
    for (size_t k = 0; k < views.size(); ++k) {
      const View& v = scene->views[views[k]];
      Image L = frame_of(*frames, int64_t(k));
      if (!L.same_size(v.image))
        throw NodeError("frame " + std::to_string(k) + " is " + std::to_string(L.width) + "x" + std::to_string(L.height) +
                        ", view " + v.name + " is " + std::to_string(v.image.width) + "x" + std::to_string(v.image.height));
      std::vector<Image> parts{std::move(L)};
      for (size_t r = 1; r < renders.size(); ++r) parts.push_back(frame_of(*renders[r], int64_t(k)));
      const auto ldr = [&](const Image& radiance) { return ldr_from_radiance(radiance, v.exposure, crf); };
      const ImageScores sc = score_render_parts(parts, ldr, v.image);
      psnr += sc.psnr;
      ssim += sc.ssim;
    }
    psnr /= double(views.size());
    ssim /= double(views.size());
    ctx.metric("rgb_ldr_psnr", psnr);
    ctx.metric("rgb_ldr_ssim", ssim);
    ctx.output("metrics", std::make_shared<Json>(nlohmann::json{{"rgb_ldr_psnr", psnr}, {"rgb_ldr_ssim", ssim}}));
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_compare_input);
}  // namespace iif
