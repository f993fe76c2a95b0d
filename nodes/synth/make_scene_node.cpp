// synth.make_scene — renders a procedural indoor room into the FIPT/IRIS/IIF scene layout
// (docs/method.md §1.3) with simulated single-view priors (docs/method.md §2 layout), as a FileSet
// that the engine writes under --out.
//
// Parameters
//   preset         tiny | demo | large (views, resolution, spp; docs/synthetic-data.md)
//   seed           room layout, colours, cameras, noise and priors
//   spp, views     overrides of the preset (0 = the preset's value)
//   input          ldr: train/Image holds the PNGs (HDR copies in train/ImageHDR);
//                  hdr: train/Image holds the EXRs (LDR copies in train/ImageLDR)
//   priors, prior_version, K, prior_difficulty (easy | medium | hard: PriorSimOptions::preset)
//                  and the prior_* effect strengths (PriorSimOptions defaults; one that differs
//                  from its default overrides the rung's value)
//
// Outputs
//   files   FileSet of the whole scene folder
//   report  Json: coverage per object, exposure statistics, candidate calibration PSNRs
//
// The large preset is meant for `iif scene make` (which streams to disk); through this node
// it is held in memory (~1-2 GB).
#include <iterator>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "iif/param_binding.h"
#include "iif/registry.h"
#include "iif/values.h"
#include "synth/dataset.h"
#include "synth/priors.h"

namespace iif {
namespace {

// The prior_* effect strengths a graph asks for: PriorSimOptions' tunable fields by name
// (synth::prior_option_fields), each starting at its easy default. The float fields are held as
// doubles because the schema has always declared their defaults as the float widened to double
// (0.3499999940395355 for 0.35f); a float field would declare the number as written and change
// docs/nodes.md and the cache keys. view_faithful_prob is a field but not a parameter: it keeps
// its default, so it never overrides the rung.
struct PriorEffectParams {
  std::map<std::string, double> floats;
  std::map<std::string, int> ints;

  PriorEffectParams() {
    synth::PriorSimOptions easy;
    for (const synth::PriorOptionField& f : synth::prior_option_fields(easy))
      if (f.f)
        floats[f.name] = *f.f;
      else
        ints[f.name] = *f.i;
  }

  // The effects as the simulator's options (each float field as the float the simulator uses).
  synth::PriorSimOptions asked() const {
    synth::PriorSimOptions o;
    for (const synth::PriorOptionField& f : synth::prior_option_fields(o))
      if (f.f)
        *f.f = float(floats.at(f.name));
      else
        *f.i = ints.at(f.name);
    return o;
  }
};

// The node's parameters: the dataset's options (their defaults are the parameter defaults), the
// preset and the prior rung by name, and the requested prior_* effect strengths (PriorEffectParams).
struct MakeSceneOptions : synth::DatasetOptions {
  std::string preset_name = synth::DatasetOptions{}.preset.name;
  std::string prior_difficulty = "easy";  // the rung whose values are PriorSimOptions' defaults
  PriorEffectParams prior_effects;
};

// Each parameter once (iif/param_binding.h): its default is the field's.
const ParamBinder<MakeSceneOptions>& make_scene_params() {
  using O = MakeSceneOptions;
  const auto effect_f = [](const char* field) { return [field](O& o) -> double& { return o.prior_effects.floats.at(field); }; };
  const auto effect_i = [](const char* field) { return [field](O& o) -> int& { return o.prior_effects.ints.at(field); }; };
  static const auto params =
      ParamBinder<O>()
          .param_enum("preset", &O::preset_name, synth::preset_names(), "scene size: tiny (tests), demo, large (benchmarks)")
          .param_int("seed", &O::seed, 0, {}, "seed of the layout, cameras, render noise and priors")
          .param_int("spp", &O::spp, 0, 1 << 16, "path-traced samples per pixel; 0 = the preset's")
          .param_int("views", &O::views, 0, 100000, "number of views; 0 = the preset's")
          .param_enum("input", &O::input, {"ldr", "hdr"}, "which images go into train/Image")
          .param_bool("priors", &O::write_priors, "write the simulated single-view priors")
          .param_string("prior_version", &O::prior_version, "folder name under 1_single_view_prediction")
          .param_int("K", field_path(&O::priors, &synth::PriorSimOptions::K), 1, 256, "candidates per view")
          .param_float("prior_scale_sigma", effect_f("scale_sigma"), 0, 3, "std of the log overall gain per (view, object, sample)")
          .param_float("prior_channel_sigma", effect_f("channel_sigma"), 0, 3, "std of the per-channel log gains")
          .param_float("prior_offset_sigma", effect_f("offset_sigma"), 0, 1, "std of the additive per-channel offset")
          .param_float("prior_shading_max", effect_f("shading_max"), 0, 3, "baked shading exponent gamma ~ U(0, max)")
          .param_float("prior_tint_sigma", effect_f("tint_sigma"), 0, 3, "std of the low-frequency log tint")
          .param_int("prior_tint_grid", effect_i("tint_grid"), 2, 64, "control points per image side of the tint")
          .param_float("prior_noise_sigma", effect_f("noise_sigma"), 0, 1, "per-pixel Gaussian noise std")
          .param_float("prior_outlier_prob", effect_f("outlier_prob"), 0, 1, "probability of an outlier per (view, object, sample)")
          .param_float("prior_rough_scale_sigma", effect_f("rough_scale_sigma"), 0, 3, "std of the log roughness gain")
          .param_float("prior_rough_bias_sigma", effect_f("rough_bias_sigma"), 0, 1, "std of the roughness bias")
          .param_float("prior_rough_noise_sigma", effect_f("rough_noise_sigma"), 0, 1, "per-pixel roughness noise std")
          .param_float("prior_metal_bias_sigma", effect_f("metal_bias_sigma"), 0, 1, "std of the metallic bias")
          .param_float("prior_metal_noise_sigma", effect_f("metal_noise_sigma"), 0, 1, "per-pixel metallic noise std")
          .param_float("prior_metal_flip_prob", effect_f("metal_flip_prob"), 0, 1, "probability that an object's metallic flips")
          // view-level errors, shared by the K samples of a view (synth/priors.h 7a-e)
          .param_float("prior_view_shading_max", effect_f("view_shading_max"), 0, 3, "per-view baked shading exponent ~ U(0, max)")
          .param_float("prior_view_scale_sigma", effect_f("view_scale_sigma"), 0, 3, "std of the log overall gain per (view, object)")
          .param_float("prior_view_channel_sigma", effect_f("view_channel_sigma"), 0, 3, "std of the per-channel log gains per (view, object)")
          .param_float("prior_highlight_bake", effect_f("highlight_bake"), 0, 10, "fraction of the view's glossy highlights baked into albedo")
          .param_float("prior_highlight_roughness", effect_f("highlight_roughness"), 0.001, 1, "roughness where the highlight weight reaches 0")
          .param_int("prior_highlight_radius", effect_i("highlight_radius"), 1, 64, "box radius (px) of the local shading mean")
          .param_float("prior_detail_sigma", effect_f("detail_sigma"), 0, 3, "std of the log gain of the per-view image-space detail")
          .param_float("prior_detail_period", effect_f("detail_period"), 1, 1000, "feature size of the detail pattern (px)")
          .param_float("prior_warp_px", effect_f("warp_px"), 0, 100, "std of the per-view texture displacement (px)")
          .param_float("prior_warp_period", effect_f("warp_period"), 1, 10000, "feature size of the displacement field (px)")
          .param_float("prior_view_tint_sigma", effect_f("view_tint_sigma"), 0, 3, "std of the per-view log tint")
          .param_int("prior_view_tint_grid", effect_i("view_tint_grid"), 2, 64, "control points per image side of the per-view tint")
          .param_float("prior_view_sample_jitter", effect_f("view_sample_jitter"), 0, 10, "relative per-sample perturbation of the view-level errors")
          // the difficulty ladder and its errors outside the per-object affine model (synth/prior_hard.h)
          .param_enum("prior_difficulty", &O::prior_difficulty,
                      {std::begin(synth::PriorSimOptions::kDifficulties), std::end(synth::PriorSimOptions::kDifficulties)},
                      "rung of the prior ladder (PriorSimOptions::preset); a prior_* param set to anything but "
                      "its default overrides the rung's value")
          .param_float("prior_material_scale_sigma", effect_f("material_scale_sigma"), 0, 3, "std of the log gain per object, shared by every view")
          .param_float("prior_material_channel_sigma", effect_f("material_channel_sigma"), 0, 3, "std of the per-channel log gains per object, shared by every view")
          .param_float("prior_colour_shading", effect_f("colour_shading"), 0, 5, "exponent of the HDR's chromaticity relative to the albedo baked into albedo")
          .param_int("prior_bleed_px", effect_i("bleed_px"), 0, 64, "radius (px) of the band along object boundaries blurred across objects")
          .param_float("prior_tone_sigma", effect_f("tone_sigma"), 0, 3, "std of the per-(view, object) log gamma and S-curve strength")
          .param_float("prior_lowfreq_sigma", effect_f("lowfreq_sigma"), 0, 3, "std of the log gain of the per-view coloured low-frequency field")
          .param_float("prior_lowfreq_period", effect_f("lowfreq_period"), 1, 10000, "feature size (px) of the low-frequency field")
          .param_float("prior_gloss_metal_confusion", effect_f("gloss_metal_confusion"), 0, 1, "per (view, object) probability that glossy dielectric and metal swap");
  return params;
}

NodeDef make_scene_def() {
  NodeSchema s("synth.make_scene", synth::kGeneratorVersion,
               "Procedural indoor room rendered into the FIPT/IIF layout with ground truth and simulated "
               "RGB<->X-style priors");
  s.output("files", "FileSet", "the scene folder (scene.obj, train/..., 1_single_view_prediction/...)")
      .output("report", "Json", "coverage, exposure and prior-calibration numbers");
  make_scene_params().declare(s);

  auto run = [](NodeContext& ctx) {
    const MakeSceneOptions o = make_scene_params().fill(ctx);
    synth::DatasetOptions opt = o;
    opt.preset = synth::preset_by_name(o.preset_name);
    // The rung first (with the K and seed asked for); then every prior_* effect the graph set to
    // anything but its (easy) default.
    synth::PriorSimOptions rung = synth::PriorSimOptions::preset(o.prior_difficulty);
    rung.K = o.priors.K;
    rung.seed = o.seed;
    opt.priors = synth::rung_with_overrides(rung, o.prior_effects.asked());
    if (opt.input != "ldr" && opt.input != "hdr") throw NodeError("input: expected ldr or hdr");
    opt.progress = [&ctx](double f, const std::string& m) { ctx.progress(f, m); };
    opt.cancelled = [&ctx] { return ctx.cancelled(); };

    synth::MemorySink sink;
    synth::DatasetReport rep = synth::generate_dataset(opt, sink);
    std::vector<FileSet::File> files;
    files.reserve(sink.files.size());
    for (auto& f : sink.files) files.push_back({std::move(f.path), std::move(f.bytes)});
    ctx.output("files", std::make_shared<FileSet>(std::move(files)));
    ctx.output("report", std::make_shared<Json>(rep.to_json()));
    for (const std::string& w : rep.warnings) ctx.warn(w);
    ctx.metric("min_views_per_object", rep.min_views_per_object);
    ctx.metric("candidate0_psnr", rep.candidate0_psnr);
    ctx.metric("candidate0_affine_psnr", rep.candidate0_affine_psnr);
    ctx.metric("emitter_saturated_fraction", rep.emitter_saturated_fraction);
    ctx.metric("well_exposed_fraction", rep.well_exposed_fraction);
  };
  return NodeDef{std::move(s), run, {}};
}

}  // namespace
}  // namespace iif

IIF_REGISTER_NODE(iif::make_scene_def);
