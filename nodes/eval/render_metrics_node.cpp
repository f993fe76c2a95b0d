// eval.render_metrics — extended evaluation: emission, re-rendered images, camera response
// ------------------------------------------------------------------------------------------
// docs/method.md §11.4: the evaluation beyond the material maps. Given the final materials, the
// solved emitters and the fitted camera response:
//   emission_iou, emission_log_l2  emitting masks / MSE(ln(1 + E)) of the emission seen in each
//                                  training view (emission_spp sub-pixel rays cast on the fly and
//                                  averaged per pixel, like the stratified Emit truth) against
//                                  the Emit truth;
//   rgb_ldr_psnr, rgb_ldr_ssim     path-traced re-render of the selected training views through
//                                  the fitted CRF and the view's exposure, against the input LDR;
//   rgb_hdr_psnr, rgb_hdr_ssim     the same radiance as clip(exposure * L, 0, 1) against the true
//                                  HDR (the input for HDR scenes, or `hdr_dir` for LDR scenes);
//   crf_l2                         fitted vs true response (scene's crf.npy), 1024 samples.
// The re-render's PSNR and SSIM are by default those of the noise-free re-render
// (docs/evaluation.md "The re-render metric"): "debiased" (v5) renders each view twice with spp/2
// samples and independent seeds, and score_debiased (eval/material_metrics.h) estimates from the
// two what the converged image scores, instead of what spp samples of noise score ("plain", the
// metric before v5: at the demo's 512 samples 0.65 dB under the converged value); "jackknife"
// (the default since v6) renders four spp/4 quarters and removes from each half the bias the
// tone curve puts on a noisy mean before scoring the two halves so (jackknife_corrected): as
// close to the converged scores at 128 samples as "debiased" at 256.
// Metrics whose truth is absent are not published (the node says which it skipped).
// The materials are baked into triangle tiles first (fusion/baked_materials.h) so path tracing
// never queries the neural field per bounce. The bake must be fine enough not to be the error
// being measured: on the demo scene the TRUE materials baked at 2^18 texels (tiles <= 256) score
// 24.8 dB against the input instead of 27.3 dB unbaked (walls and floor are two triangles each);
// 2^22 texels with tiles up to 1024 (the default) give 27.2 dB (docs/inverse-rendering.md).
//
// Parameters: spp, metric, max_depth (bounces), view_stride (every n-th view is re-rendered),
// max_views (at most this many of those, spread evenly: the re-render is the node's cost, and
// without a cap it grows with the views — 25 views of 640 x 320 at the method's 200), texel_budget
// / max_tile (bake resolution), hdr_dir, emission_spp / emission_pattern.
// Metrics seconds_emission (with the ray scene's build) / seconds_bake / seconds_rerender /
// seconds_scores and rerender_rays say where the node's time goes (docs/benchmarks.md).
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <functional>
#include <system_error>

#include "core/image_io.h"
#include "core/rng.h"
#include "eval/material_metrics.h"
#include "eval/render_metrics.h"
#include "export/emission_map.h"
#include "fusion/baked_materials.h"
#include "iif/param_binding.h"
#include "iif/registry.h"
#include "iif/values.h"
#include "ipt/brackets.h"
#include "ipt/values.h"
#include "render/gbuffer.h"
#include "render/path_tracer.h"
#include "render/ray_scene.h"
#include "render/subpixel_params.h"
#include "scene/scene.h"

namespace iif {
namespace {

namespace fs = std::filesystem;

Hash128 hdr_dir_fingerprint(const nlohmann::json& params) {
  Hasher h;
  std::string dir = params.value("hdr_dir", std::string());
  h.str(dir);
  std::error_code ec;
  if (!dir.empty() && fs::is_directory(dir, ec))
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      if (!e.is_regular_file()) continue;
      h.str(e.path().filename().string()).pod(uint64_t(e.file_size(ec)));
      h.pod(int64_t(fs::last_write_time(e.path(), ec).time_since_epoch().count()));
    }
  return h.finish();
}

enum class RerenderMetric { Debiased, Jackknife, Plain };

// One view's re-render: the independent renders score_render_parts scores (one for the plain
// metric, two halves for the debiased one, four quarters for the jackknife) and the spp-sample
// image they make together (the files).
struct Rerender {
  std::vector<Image> parts;
  Image mean;
};

// The mean of images of equal size weighted by their sample counts (in float, in part order).
Image weighted_mean(const std::vector<const Image*>& images, const std::vector<int>& counts) {
  Image m = *images[0];
  int total = 0;
  for (int c : counts) total += c;
  for (size_t i = 0; i < m.data.size(); ++i) {
    float v = 0;
    for (size_t k = 0; k < images.size(); ++k) v += float(counts[k]) * images[k]->data[i];
    m.data[i] = v / float(total);
  }
  return m;
}

Rerender rerender_view(const PathTracer& pt, const Camera& camera, PathTracerOptions opt, int view,
                       RerenderMetric metric, RenderStats& stats) {
  Rerender r;
  if (metric == RerenderMetric::Plain) {
    r.parts.push_back(pt.render(camera, opt, view, &stats));
    r.mean = r.parts[0];
    return r;
  }
  // The first part keeps the plain render's seed; every other part gets its own, so every
  // pixel's stream differs (PathTracer::render draws pixel streams from mix_seed(seed, view,
  // pixel)): independent noises.
  const int spp = opt.spp, parts = metric == RerenderMetric::Jackknife ? 4 : 2;
  const uint64_t seed = opt.seed;
  std::vector<int> counts;
  for (int k = 0; k < parts; ++k) {
    opt.spp = parts == 2 ? (k == 0 ? spp - spp / 2 : spp / 2) : spp / 4;
    opt.seed = k == 0 ? seed : k == 1 ? mix_seed(seed, 0xb5eedull) : mix_seed(seed, 0xb5eedull, uint64_t(k));
    r.parts.push_back(pt.render(camera, opt, view, &stats));
    counts.push_back(opt.spp);
  }
  std::vector<const Image*> all;
  for (const Image& p : r.parts) all.push_back(&p);
  r.mean = weighted_mean(all, counts);
  return r;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Each parameter once (iif/param_binding.h): its default is the field's.
struct RenderMetricsOptions {
  // The jackknife at 128 samples is as close to the converged scores as the two-halves metric at
  // 256 (docs/evaluation.md, "The jackknife"): half the re-render's cost.
  int spp = 128;
  RerenderMetric metric = RerenderMetric::Jackknife;
  PathTracerOptions::Sampler sampler = PathTracerOptions::Sampler::Random;
  int max_depth = 16;
  size_t view_stride = 8;
  size_t max_views = 4;  // the demo's 32 views at stride 8 are 4: unchanged there
  int64_t texel_budget = 1 << 22;
  int max_tile = 1024;
  std::string hdr_dir;
};

const ParamBinder<RenderMetricsOptions>& render_metrics_params() {
  using O = RenderMetricsOptions;
  static const auto params =
      ParamBinder<O>()
          .param_int("spp", &O::spp, 1, 1 << 16, "path-traced samples per pixel of the re-renders")
          .param_enum("metric", &O::metric,
                      {{"debiased", RerenderMetric::Debiased},
                       {"jackknife", RerenderMetric::Jackknife},
                       {"plain", RerenderMetric::Plain}},
                      "debiased: the noise-free re-render's PSNR/SSIM, estimated from two independent spp/2 renders; "
                      "jackknife: the same from four spp/4 renders, with the tone curve's bias on a noisy mean "
                      "removed to first order (spp a multiple of 4); "
                      "plain: the scores of the spp-sample image, Monte-Carlo noise included")
          .param_enum("sampler", &O::sampler,
                      {{"random", PathTracerOptions::Sampler::Random}, {"sobol", PathTracerOptions::Sampler::Sobol}},
                      "the re-render's per-pixel numbers: independent (random) or Owen-scrambled Sobol, stratified "
                      "within each pixel (render/path_sampler.h)")
          .param_int("max_depth", &O::max_depth, 1, 64,
                     "bounces of the re-render path tracer (Russian roulette from 3; at least the input's)")
          .param_int("view_stride", &O::view_stride, 1, 100000, "re-render every n-th training view")
          .param_int("max_views", &O::max_views, 1, 100000,
                     "at most this many of those views, spread evenly over them (the re-render's cost stops "
                     "growing with the views)")
          .param_int("texel_budget", &O::texel_budget, 1 << 10, 1 << 26, "texels of the material bake used by the path tracer")
          .param_int("max_tile", &O::max_tile, 4, 4096, "largest triangle tile of the bake, texels per side")
          .param_string("hdr_dir", &O::hdr_dir, "folder of true HDR views (<view>.exr) for LDR scenes; empty: none");
  return params;
}

NodeDef make_render_metrics() {
  NodeSchema s("eval.render_metrics", 8,
               "emission IoU / log-L2, re-rendered LDR/HDR PSNR+SSIM and CRF error of a reconstruction");
  add_subpixel_params(s, "emission_");
  s.input("scene", "Scene")
      .input("field", "MaterialField", "final materials")
      .input("emitters", "EmitterSet")
      .optional_input("crf", "CameraResponse", "fitted response (LDR scenes); identity when absent")
      .output("metrics", "Json", "the metrics by name")
      .output("renders", "FileSet", "rerender/<view>.png (LDR) and .exr (radiance), emission/<view>.exr");
  render_metrics_params().declare(s);
  NodeDef def{std::move(s), nullptr, hdr_dir_fingerprint};
  def.run = [](NodeContext& ctx) {
    auto scene = ctx.require<Scene>("scene");
    auto field = ctx.require<MaterialField>("field");
    auto em = ctx.require<ipt::EmitterSet>("emitters");
    auto crf_value = ctx.input_as<ipt::CameraResponse>("crf");
    const SubpixelSampling emission_sampling = subpixel_sampling_params(ctx, "emission_");
    const RenderMetricsOptions o = render_metrics_params().fill(ctx);
    if (o.metric == RerenderMetric::Debiased && o.spp < 2)
      throw NodeError("param 'spp' = " + std::to_string(o.spp) +
                      ": the debiased metric renders two independent halves; give spp >= 2 or metric \"plain\"");
    if (o.metric == RerenderMetric::Jackknife && o.spp % 4 != 0)
      throw NodeError("param 'spp' = " + std::to_string(o.spp) +
                      ": the jackknife metric renders four equal quarters; give a multiple of 4");
    using Clock = std::chrono::steady_clock;
    auto t0 = Clock::now();
    const auto ray_scene = ray_scene_for_node(scene->mesh);
    const RayScene& rays = *ray_scene;
    nlohmann::json metrics = nlohmann::json::object();
    std::vector<FileSet::File> files;
    std::vector<std::string> skipped;

    // Emission, over every view, pooled view by view (no view's maps kept but the re-rendered
    // views', whose emission/<view>.exr the files hold).
    // The brackets left out of the strided views (v8): a bracket (ipt/brackets.h) reads the
    // lights and is mostly black elsewhere, so it would score the re-render on its few bright
    // pixels.
    const std::vector<size_t> selected =
        rerender_views(ipt::normal_views(*scene), scene->views.size(), o.view_stride, o.max_views);
    bool every_truth = !scene->views.empty();
    for (const View& view : scene->views) every_truth = every_truth && !view.truth.emission.empty();
    EmissionScoreSums emission_sums;
    std::vector<Image> selected_emission(selected.size());  // beside selected
    const EmissionMapper emission(rays, em->emitters);
    for (size_t v = 0; v < scene->views.size(); ++v) {
      Image pred = emission.render(scene->views[v].camera, emission_sampling, v);
      try {
        if (every_truth) emission_sums.add(pred, scene->views[v].truth.emission);
      } catch (const std::invalid_argument& e) {
        throw NodeError(e.what());
      }
      const auto at = std::find(selected.begin(), selected.end(), v);
      if (at != selected.end()) selected_emission[size_t(at - selected.begin())] = std::move(pred);
    }
    const double seconds_emission = seconds_since(t0);
    if (every_truth) {
      const EmissionScores es = emission_sums.scores();
      metrics["emission_iou"] = es.iou;
      metrics["emission_log_l2"] = es.log_l2;
    } else {
      skipped.push_back("emission (no Emit ground truth)");
    }

    // CRF.
    CrfTable fitted = crf_value ? crf_value->table(1024) : CrfTable{};
    if (scene->ldr && crf_value && !scene->truth_crf.empty())
      metrics["crf_l2"] = crf_l2(fitted, scene->truth_crf);
    else
      skipped.push_back(scene->ldr ? "crf_l2 (no fitted or no true response)" : "crf_l2 (HDR input)");

    // Re-renders.
    ctx.progress(0.05, "baking materials");
    t0 = Clock::now();
    AtlasOptions atlas;
    atlas.texel_budget = o.texel_budget;
    atlas.max_tile = o.max_tile;
    BakedMaterials baked(scene->mesh, *field, atlas);
    const double seconds_bake = seconds_since(t0);
    double seconds_rerender = 0, seconds_scores = 0;
    RenderStats rerender_rays;
    PathTracer pt(rays, baked, em->emitters);
    PathTracerOptions opt;
    opt.spp = o.spp;
    opt.max_depth = o.max_depth;
    opt.sampler = o.sampler;
    opt.seed = ctx.seed();
    const std::string& hdr_dir = o.hdr_dir;
    double ldr_psnr = 0, ldr_ssim = 0, hdr_psnr = 0, hdr_ssim = 0;
    int n_ldr = 0, n_hdr = 0;
    for (size_t i = 0; i < selected.size(); ++i) {
      const size_t v = selected[i];
      ctx.check_cancelled();
      ctx.progress(0.1 + 0.9 * double(i) / double(selected.size()), "re-rendering " + scene->views[v].name);
      const View& view = scene->views[v];
      t0 = Clock::now();
      const Rerender rr = rerender_view(pt, view.camera, opt, int(v), o.metric, rerender_rays);
      const Image& L = rr.mean;
      seconds_rerender += seconds_since(t0);
      t0 = Clock::now();
      files.push_back({"rerender/" + view.name + ".exr", encode_exr(L)});
      files.push_back({"emission/" + view.name + ".exr", encode_exr(selected_emission[i])});
      Image hdr_truth;
      if (scene->ldr) {
        auto ldr = [&](const Image& radiance) { return ldr_from_radiance(radiance, view.exposure, fitted); };
        files.push_back({"rerender/" + view.name + ".png", encode_png(ldr(L))});
        const ImageScores sc = score_render_parts(rr.parts, ldr, view.image);
        ldr_psnr += sc.psnr;
        ldr_ssim += sc.ssim;
        ++n_ldr;
        fs::path p = fs::path(hdr_dir) / (view.name + ".exr");
        std::error_code ec;
        if (!hdr_dir.empty() && fs::exists(p, ec)) hdr_truth = read_image(p);
      } else {
        hdr_truth = view.image;
        files.push_back({"rerender/" + view.name + ".png", encode_png(hdr_for_comparison(L, view.exposure))});
      }
      if (!hdr_truth.empty()) {
        if (!hdr_truth.same_size(L)) throw NodeError("HDR truth for view " + view.name + " has another resolution");
        auto hdr = [&](const Image& radiance) { return hdr_for_comparison(radiance, view.exposure); };
        const ImageScores sc = score_render_parts(rr.parts, hdr, hdr(hdr_truth));
        hdr_psnr += sc.psnr;
        hdr_ssim += sc.ssim;
        ++n_hdr;
      }
      seconds_scores += seconds_since(t0);
    }
    if (n_ldr) {
      metrics["rgb_ldr_psnr"] = ldr_psnr / n_ldr;
      metrics["rgb_ldr_ssim"] = ldr_ssim / n_ldr;
    } else {
      skipped.push_back("rgb_ldr (HDR input)");
    }
    if (n_hdr) {
      metrics["rgb_hdr_psnr"] = hdr_psnr / n_hdr;
      metrics["rgb_hdr_ssim"] = hdr_ssim / n_hdr;
    } else {
      skipped.push_back("rgb_hdr (no true HDR images: set hdr_dir)");
    }
    for (auto it = metrics.begin(); it != metrics.end(); ++it) ctx.metric(it.key(), it.value().get<double>());
    // Timings are metrics only (not in the cached `metrics` Json, which must not change between runs).
    ctx.metric("seconds_emission", seconds_emission);
    ctx.metric("seconds_bake", seconds_bake);
    ctx.metric("seconds_rerender", seconds_rerender);
    ctx.metric("seconds_scores", seconds_scores);  // the scores, the files' encoding, reading the HDR truth
    ctx.metric("rerender_rays", double(rerender_rays.total()));  // closest-hit + shadow rays of the re-renders
    for (const auto& s : skipped) ctx.info("not evaluated: " + s);
    ctx.output("metrics", std::make_shared<Json>(metrics));
    ctx.output("renders", std::make_shared<FileSet>(std::move(files)));
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_render_metrics);
}  // namespace iif
