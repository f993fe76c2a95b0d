// relight.compare — PSNR / SSIM of a relit reconstruction against the ground-truth relight
// -------------------------------------------------------------------------------------------
// Both frame stacks ([N, H, W, 3] radiance) are compared as clip(exposure * L, 0, 1), 8-bit
// quantised (the rgb_hdr protocol of eval.render_metrics), with the exposure of the view whose
// camera rendered them. Publishes relight_psnr and relight_ssim (means over the frames), and a
// side-by-side PNG per frame (ours | truth | 4x absolute error).
#include "core/image_io.h"
#include "eval/material_metrics.h"
#include "eval/render_metrics.h"
#include "iif/registry.h"
#include "relight/relight_render.h"

namespace iif {
namespace {

NodeDef make_relight_compare() {
  NodeSchema s("relight.compare", 1, "PSNR/SSIM of relit frames against ground-truth relit frames");
  s.input("scene", "Scene", "exposures and view names")
      .input("ours", "Tensor", "relight.render images")
      .input("truth", "Tensor", "relight.truth images")
      .output("metrics", "Json", "relight_psnr, relight_ssim")
      .output("files", "FileSet", "relight/compare_<view>.png")
      .param_json("views", nlohmann::json::array({0}), "the views both stacks were rendered from (same as theirs)");
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    auto scene = ctx.require<Scene>("scene");
    auto ours = ctx.require<Tensor>("ours");
    auto truth = ctx.require<Tensor>("truth");
    auto views = selected_views(ctx, *scene);
    if (ours->shape != truth->shape || ours->shape.size() != 4 || size_t(ours->shape[0]) != views.size())
      throw NodeError("ours and truth must both be [" + std::to_string(views.size()) + ", H, W, 3] stacks");
    double psnr = 0, ssim = 0;
    std::vector<FileSet::File> files;
    for (size_t k = 0; k < views.size(); ++k) {
      const View& v = scene->views[views[k]];
      Image a = hdr_for_comparison(frame_of(*ours, int64_t(k)), v.exposure);
      Image b = hdr_for_comparison(frame_of(*truth, int64_t(k)), v.exposure);
      const ImageScores sc = score(a, b);  // one pass: PSNR and SSIM from the same quantised pair
      psnr += sc.psnr;
      ssim += sc.ssim;
      Image side(a.width * 3, a.height, 3);
      for (int y = 0; y < a.height; ++y)
        for (int x = 0; x < a.width; ++x) {
          Vec3f pa = rgb_at(a, x, y), pb = rgb_at(b, x, y), d = pa - pb;
          set_rgb(side, x, y, pa);
          set_rgb(side, x + a.width, y, pb);
          set_rgb(side, x + 2 * a.width, y, Vec3f(std::abs(d.x), std::abs(d.y), std::abs(d.z)) * 4.0f);
        }
      files.push_back({"relight/compare_" + v.name + ".png", encode_png(side)});
    }
    psnr /= double(views.size());
    ssim /= double(views.size());
    ctx.metric("relight_psnr", psnr);
    ctx.metric("relight_ssim", ssim);
    ctx.output("metrics", std::make_shared<Json>(nlohmann::json{{"relight_psnr", psnr}, {"relight_ssim", ssim}}));
    ctx.output("files", std::make_shared<FileSet>(std::move(files)));
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_relight_compare);
}  // namespace iif
