// fusion.ngp_match — NGP distribution matching (docs/method.md §4–5)
// -----------------------------------------------------------------------------------------
// Trains a neural material field f(x) -> Laplace(μ, b) for albedo RGB, roughness and metallic,
// jointly with the per-(segment, candidate) affine transforms and assignment logits, by matching
// each training ray's predicted Laplace to the reference Laplace mixture of its segment's K
// transformed candidates (KL data loss + label loss + identity regulariser, Adam).
//
// Inputs:  scene (mesh + cameras, for jittered rays), gbuffers (pixel-centre hits: the scene
//          cube and the valid-pixel mask), candidates, segments, alignment (initial transforms and
//          logits; optional: identity when unconnected).
// Outputs: field (MaterialField, kind "ngp"), alignment (learned transforms + logits).
// Metrics: loss, data_loss, label_loss, reg_loss (last epoch means), rays_per_second, seconds,
//          steps, training_pixels, masked_rays, sanitised_parameters, batch, tau_interval (as used).
//
// Every parameter of docs/method.md §5 is a parameter here with the published default, except batch
// and tau_interval, which by default follow the budget rule (learn/ngp_budget.h) from the scene's
// training rays: it reproduces the published values at the published size and gives a small
// scene enough steps and decaying temperatures. graphs/sets/published.json pins the published
// values; graphs/sets/demo.json is the demo's measured set (docs/fusion-training.md).
// Rays: `rays = "jittered"` casts one uniformly jittered sub-pixel ray per sample through the
// mesh (Embree), as the published training does; `"centre"` reuses the pixel-centre G-buffer.
// A ray that misses, or hits an object other than its pixel's segment, is masked out.
// Implementation: nodes/learn/ngp_problem.h (pixels, cube, rays), nodes/learn/ngp_trainer.h.
#include <algorithm>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "fusion/alignment.h"
#include "fusion/candidates.h"
#include "fusion/segments.h"
#include "iif/param_binding.h"
#include "iif/registry.h"
#include "learn/ngp_budget.h"
#include "learn/ngp_field.h"
#include "learn/ngp_problem.h"
#include "learn/ngp_trainer.h"
#include "render/gbuffer.h"
#include "scene/scene.h"

namespace iif {
namespace {

// The node's parameters: the trainer's configuration (its defaults are the published values of
// docs/method.md §5), except that batch and tau_interval default to the budget rule, plus how the
// training rays are cast.
struct NgpMatchOptions {
  NgpTrainConfig train = [] {
    NgpTrainConfig c;
    c.batch = 0;          // 0: from the scene's training rays (learn/ngp_budget.h)
    c.tau_interval = -1;  // -1: steps / 63 (learn/ngp_budget.h)
    return c;
  }();
  bool jittered_rays = true;  // false: the pixel-centre G-buffer hits
  bool check_object = true;
};

// Each parameter once: its default is the field's (NgpTrainConfig, HashGridConfig, AdamConfig).
const ParamBinder<NgpMatchOptions>& ngp_match_params() {
  using O = NgpMatchOptions;
  using C = NgpTrainConfig;
  const auto train = [](auto member) { return field_path(&O::train, member); };
  const auto grid = [](auto member) { return field_path(&O::train, &C::grid, member); };
  const auto adam = [](auto member) { return field_path(&O::train, &C::adam, member); };
  static const auto params =
      ParamBinder<O>()
          .param_int("levels", grid(&HashGridConfig::levels), 1, 64, "hash grid levels L")
          .param_int("log2_table", grid(&HashGridConfig::log2_table), 4, 26, "log2 of the hash table entries per level")
          .param_int("base_resolution", grid(&HashGridConfig::base_resolution), 1, 1 << 16, "coarsest grid resolution")
          .param_float("per_level_scale", grid(&HashGridConfig::per_level_scale), 1.0, 4.0, "resolution growth per level")
          .param_int("epochs", train(&C::epochs), 0, 100000, "passes over all training pixels")
          .param_int("batch", train(&C::batch), 0, 1 << 24,
                     "rays per Adam step (0: from the scene's training rays, learn/ngp_budget.h; published 65536)")
          .param_float("lr", train(&C::lr), 0.0, 1e6, "Adam learning rate")
          .param_int("lr_halving_epochs", train(&C::lr_halving_epochs), 0, 100000,
                     "halve the learning rate every this many epochs (0: never)")
          .param_float("alignment_lr_ratio", train(&C::alignment_lr_ratio), 0.0, 1e6,
                       "learning rate of the transforms and logits as a multiple of lr (1: one lr, as published)")
          .param_float("adam_beta1", adam(&AdamConfig::beta1), 0.0, 0.999999, "Adam beta1")
          .param_float("adam_beta2", adam(&AdamConfig::beta2), 0.0, 0.99999999, "Adam beta2")
          .param_float("adam_eps", adam(&AdamConfig::eps), 0.0, 1.0, "Adam epsilon")
          .param_float("w_data", train(&C::w_data), 0.0, 1e6, "weight of the KL data loss")
          .param_float("w_label", train(&C::w_label), 0.0, 1e6, "weight of the label loss")
          .param_float("w_reg", train(&C::w_reg), 0.0, 1e9, "weight of the identity regulariser")
          .param_float("tau_logit", train(&C::tau_logit), 1e-12, 1e6, "initial temperature of the assignment softmax")
          .param_float("tau_err", train(&C::tau_err), 1e-12, 1e6, "initial temperature of the soft labels")
          .param_float("tau_decay", train(&C::tau_decay), 0.0, 1.0, "temperature factor every tau_interval steps")
          .param_int("tau_interval", train(&C::tau_interval), -1, 1 << 30,
                     "steps between temperature decays (-1: steps / 63, learn/ngp_budget.h; published 100; 0: never)")
          .param_float("tau_floor", train(&C::tau_floor), 1e-12, 1e6, "lower bound of both temperatures")
          .param_bool("learn_alignment", train(&C::learn_alignment),
                      "optimise transforms and logits (false: keep the input alignment)")
          .param_bool("learn_transforms", train(&C::learn_transforms),
                      "with learn_alignment: optimise the transforms too (false: keep the input transforms, learn the logits)")
          .param_bool("learn_scalar_transforms", train(&C::learn_scalar_transforms),
                      "with learn_transforms: optimise the roughness and metallic transforms too (published: true; false keeps "
                      "their input values, docs/method.md §5.6)")
          .param_enum("reg_target", train(&C::reg_to_init), {{"identity", false}, {"init", true}},
                      "what w_reg pulls the transforms toward: identity (docs/method.md §3.2) or the input alignment")
          .param_enum("grid_optimizer", train(&C::lazy_grid_adam), {{"adam", false}, {"lazy_adam", true}},
                      "hash table optimiser: dense Adam (published) or lazy Adam on touched entries only")
          .param_bool("sort_batch", train(&C::sort_batch), "Morton-sort each batch for cache locality (same loss; speed only)")
          .param_enum("rays", &O::jittered_rays, {{"jittered", true}, {"centre", false}},
                      "training rays: jittered sub-pixel or pixel centres")
          .param_bool("check_object", &O::check_object, "mask jittered rays whose hit object differs from the pixel's segment")
          .param_int("footprint_samples", train(&C::footprint_samples), 1, 64,
                     "sub-pixel rays per training pixel; the prediction is their mean (1 = docs/method.md §5.2, one ray)");
  return params;
}

void run_ngp_match(NodeContext& ctx) {
  auto scene = ctx.require<Scene>("scene");
  auto gbufs = ctx.require<GBuffers>("gbuffers");
  auto cands = ctx.require<Candidates>("candidates");
  auto segs = ctx.require<Segments>("segments");
  auto init = ctx.input_as<Alignment>("alignment");
  const NgpMatchOptions options = ngp_match_params().fill(ctx);
  NgpTrainConfig config = options.train;
  config.seed = ctx.seed();

  NgpSceneProblem made;
  try {
    made = make_ngp_problem(*scene, *gbufs, *cands, *segs, {options.jittered_rays, options.check_object});
  } catch (const std::invalid_argument& e) {
    throw NodeError(e.what());
  }
  const NgpProblem& problem = made.problem;
  const int K = problem.K;
  const int S = int(problem.num_segments());
  // Batch and temperature schedule from the scene's size unless given (the budget rule).
  const NgpBudget budget = ngp_budget(int64_t(problem.pixels.size()), config.epochs, config.batch > 0 ? config.batch : kAutoBudget,
                                      config.tau_interval >= 0 ? config.tau_interval : kAutoBudget);
  config.batch = budget.batch;
  config.tau_interval = budget.tau_interval;
  ctx.info("budget: " + std::to_string(problem.pixels.size()) + " training rays per epoch, batch " + std::to_string(budget.batch) +
           ", " + std::to_string(budget.steps) + " steps, temperature decay every " + std::to_string(budget.tau_interval));
  ctx.metric("batch", double(budget.batch));
  ctx.metric("tau_interval", double(budget.tau_interval));

  Alignment start = init ? Alignment(*init) : Alignment::identity(S, K);
  const double albedo_gain_init = start.mean_albedo_gain();
  if (start.S != S || start.K != K)
    throw NodeError("alignment has S=" + std::to_string(start.S) + ", K=" + std::to_string(start.K) +
                    "; segments/candidates have S=" + std::to_string(S) + ", K=" + std::to_string(K));

  std::unique_ptr<NgpTrainer> trainer;
  try {
    trainer = std::make_unique<NgpTrainer>(problem, config, std::move(start));
  } catch (const std::invalid_argument& e) {
    throw NodeError(e.what());
  }
  if (trainer->sanitised_parameters() > 0)
    ctx.warn("replaced " + std::to_string(trainer->sanitised_parameters()) +
             " non-finite initial transform / logit values by identity / 0");
  if (problem.pixels.empty()) {
    ctx.skip("no valid training pixel (no pixel-centre hit inside a segment): the field is untrained");
  } else {
    trainer->train(
        [&](const EpochReport& r) {
          std::ostringstream m;
          m << "epoch " << r.epoch << "/" << r.epochs << ", loss " << r.loss.total << " (data " << r.loss.data
            << ", label " << r.loss.label << ", reg " << r.loss.reg << "), lr " << r.lr << ", tau " << r.tau_logit
            << ", " << r.seconds << " s";
          ctx.progress(double(r.epoch) / std::max(1, r.epochs), m.str());
        },
        [&] { return ctx.cancelled(); });
    ctx.check_cancelled();
  }
  const LossTerms l = trainer->last_epoch_loss();
  ctx.metric("loss", l.total);
  ctx.metric("data_loss", l.data);
  ctx.metric("label_loss", l.label);
  ctx.metric("reg_loss", l.reg);
  ctx.metric("rays_per_second", trainer->rays_per_second());
  ctx.metric("seconds", trainer->train_seconds());
  ctx.metric("steps", double(trainer->steps_taken()));
  ctx.metric("training_pixels", double(problem.pixels.size()));
  ctx.metric("masked_rays", double(trainer->masked_rays()));
  ctx.metric("sanitised_parameters", double(trainer->sanitised_parameters()));
  // Contrast the albedo transforms keep, before and after (docs/results.md, learned alignment).
  ctx.metric("albedo_gain_init", albedo_gain_init);
  ctx.metric("albedo_gain", trainer->alignment().mean_albedo_gain());
  ctx.output("alignment", std::make_shared<Alignment>(std::move(trainer->alignment())));
  ctx.output("field", std::make_shared<NgpField>(std::move(trainer->model())));
}

NodeDef make_ngp_match() {
  NodeSchema s("fusion.ngp_match", 4,
               "NGP distribution matching: hash-grid field + transforms + logits trained by Laplace KL "
               "(docs/method.md §4-5)");
  s.input("scene", "Scene", "mesh and cameras (jittered training rays)")
      .input("gbuffers", "GBuffers", "pixel-centre hits: scene cube and valid-pixel mask")
      .input("candidates", "Candidates")
      .input("segments", "Segments")
      .optional_input("alignment", "Alignment", "initial transforms and logits (identity when unconnected)")
      .output("field", "MaterialField", "the trained field (kind \"ngp\")")
      .output("alignment", "Alignment", "learned transforms and logits");
  ngp_match_params().declare(s);
  return NodeDef{std::move(s), run_ngp_match, nullptr};
}

}  // namespace
IIF_REGISTER_NODE(make_ngp_match);
}  // namespace iif
