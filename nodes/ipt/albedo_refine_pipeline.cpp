#include "ipt/albedo_refine_pipeline.h"

#include <stdexcept>

#include "ipt/brackets.h"
#include "ipt/clipped_emitters.h"
#include "ipt/refine_guard.h"
#include "ipt/refine_observations.h"
#include "ipt/training_pixels.h"

namespace iif::ipt {
namespace {

// Per view: 0 where exclude_views names it. Every entry must be an integer index of the scene's views.
std::vector<uint8_t> views_used(const nlohmann::json& exclude_views, size_t views) {
  if (!exclude_views.is_array()) throw std::invalid_argument("exclude_views: expected an array of view indices");
  std::vector<uint8_t> used(views, 1);
  for (const auto& v : exclude_views) {
    if (!v.is_number_integer() || v.get<int64_t>() < 0 || size_t(v.get<int64_t>()) >= views)
      throw std::invalid_argument("exclude_views: " + v.dump() + " is not a view index in [0, " + std::to_string(views) + ")");
    used[size_t(v.get<int64_t>())] = 0;
  }
  return used;
}

// The pixels gather_observations draws from before its subset: the valid pixel-centre hits of
// the used views (or, with the cache's pixels only, the cache's pixels in those views).
size_t candidate_pixels(const GBuffers& gbuffers, const TransportCache& cache, const ObservationOptions& o) {
  const std::vector<uint8_t>* used = o.view_used.empty() ? nullptr : &o.view_used;
  if (o.all_pixels) return count_valid_hits(gbuffers, used);
  size_t n = 0;
  for (const TrainingPixel& p : cache.pixels) n += view_on(used, p.view) ? 1 : 0;
  return n;
}

// Marks in `skipped` (per object) the objects that hold one of the emitter triangles: their
// pixels hold Le, which the cache model of a non-emitter lacks. Returns their labels, each once,
// in the order of the triangles.
std::vector<std::string> skip_emitter_objects(const Mesh& mesh, const EmitterSet* emitters, std::vector<uint8_t>& skipped) {
  std::vector<std::string> labels;
  skipped.assign(mesh.num_objects(), 0);
  if (!emitters) return labels;
  for (uint32_t t : emitters->emitters.triangles) {
    if (t >= mesh.object_id.size()) continue;
    const int32_t ob = mesh.object_id[t];
    if (ob < 0 || size_t(ob) >= skipped.size() || skipped[size_t(ob)]) continue;
    skipped[size_t(ob)] = 1;
    labels.push_back(object_label(size_t(ob), mesh.object_names));
  }
  return labels;
}

// The report's holdout.objects (objects whose cells the refinement changed), and a warning for
// each one the guard put back to the input value, saying why.
nlohmann::json guard_verdicts(const GuardedRefinement& guarded, const std::vector<std::string>& names, double margin,
                              std::vector<std::string>& warnings) {
  nlohmann::json per_object = nlohmann::json::array();
  for (size_t ob = 0; ob < guarded.objects.size(); ++ob) {
    const RefineVerdict& v = guarded.objects[ob];
    if (!v.cells) continue;
    const std::string name = object_label(ob, names);
    per_object.push_back({{"object", ob}, {"name", name}, {"cells", v.cells}, {"holdout_observations", v.held_out},
                          {"holdout_mode", guarded.split.object_mode[ob] == HoldoutMode::views ? "views" : "pixels"},
                          {"holdout_loss_input", v.loss_input}, {"holdout_loss_refined", v.loss_refined},
                          {"guard", v.kept ? "refined" : v.held_out ? "reverted" : "no pixels"}});
    if (v.kept) continue;
    const std::string why =
        v.held_out ? "its refinement does not lower the held-out error by " + std::to_string(int(100 * margin + 0.5)) +
                         "% (" + std::to_string(v.loss_input) + " -> " + std::to_string(v.loss_refined) + " over " +
                         std::to_string(v.held_out) + " held-out observations)"
                   : "no held-out observation sees the cells its refinement changed";
    warnings.push_back(name + ": " + why + "; its " + std::to_string(v.cells) + " cells keep the input albedo");
  }
  return per_object;
}

}  // namespace

AlbedoRefineResult refine_albedo_with_cache(const Scene& scene, const GBuffers& gbuffers, const TransportCache& cache,
                                            const MaterialField& field, const MonotoneCrf& crf,
                                            const EmitterSet* emitters, const AlbedoRefineOptions& options) {
  AlbedoRefineResult out;
  if (emitters && options.skip_clipped_lighting) {
    const auto clipped = clipped_emitters(scene, gbuffers, observe_triangles(scene, gbuffers, crf), *emitters);
    if (!clipped.empty()) {
      std::string clipped_names, unseen_names;
      nlohmann::json list = nlohmann::json::array();
      for (const auto& e : clipped) {
        const bool unseen_part = e.holds_unseen_light();
        std::string& names = unseen_part ? unseen_names : clipped_names;
        names += (names.empty() ? "" : ", ") +
                 (unseen_part && !e.unseen() ? "the part of " + e.name + " that emits " +
                                                   std::to_string(int(100 * e.unseen_share + 0.5)) + " % of the light"
                                             : e.name);
        list.push_back({{"object", e.name}, {"pixels", e.pixels}, {"clipped", e.clipped}, {"bracket_readings", e.readings},
                        {"unseen", e.unseen()}, {"power_share", e.power_share}, {"unseen_share", e.unseen_share}});
      }
      std::string why;
      if (!clipped_names.empty())
        why = "the LDR pixels of " + clipped_names + " are clipped (and no exposure bracket reads them below the clip)";
      if (!unseen_names.empty())
        why += (why.empty() ? "" : "; ") + std::string("no view sees ") + unseen_names +
               ", whose light only the surfaces it lights say, and those clip next to it";
      out.skipped = "the lighting is not measured: " + why +
                    ", so those lights are bounded, not read, and per-cell corrections would turn the solved lighting's "
                    "error into albedo; the input field is kept (skip_clipped_lighting false refines anyway; docs/method.md §8.5)";
      out.report = {{"skipped", out.skipped}, {"clipped_emitters", list}};
      out.metrics["clipped_emitters"] = double(clipped.size());
      return out;
    }
  }
  ObservationOptions oo;
  oo.all_pixels = options.all_pixels;
  oo.pixel_fraction = options.pixel_fraction;
  oo.seed = options.seed;
  oo.max_metallic = options.max_metallic;
  oo.view_used = without_brackets(scene, views_used(options.exclude_views, scene.views.size()));  // ipt/brackets.h
  const size_t candidates = candidate_pixels(gbuffers, cache, oo);
  if (options.max_observations > 0 && double(candidates) * oo.pixel_fraction > double(options.max_observations)) {
    oo.pixel_fraction = double(options.max_observations) / double(candidates);
    out.infos.push_back("observation budget: " + std::to_string(candidates) + " pixels, a seeded " +
                        std::to_string(oo.pixel_fraction) + " of them used (max_observations " +
                        std::to_string(options.max_observations) + ")");
  }
  const std::vector<std::string> emitter_objects = skip_emitter_objects(scene.mesh, emitters, oo.object_skipped);

  out.grid = refine_grid(scene.mesh, options.cell_size, options.resolution);
  ObservationCounts counts;
  const auto obs = gather_observations(scene, gbuffers, cache, field, out.grid, oo, counts);
  if (options.check_cancelled) options.check_cancelled();

  RefineOptions ro = options.refine;
  ro.ldr = scene.ldr;
  GuardedRefinement guarded;
  if (options.holdout)
    guarded = refine_cells_guarded(obs, scene.mesh.num_objects(), crf, ro, options.guard);
  else
    guarded.result = refine_cells(obs, crf, ro);
  const RefineResult& res = guarded.result;

  out.report = {{"cell_size", out.grid.cell_size},
                {"observations", obs.size()},
                {"cells_seen", res.cells_seen},
                {"cells_refined", res.cells_refined},
                {"cells_kept", res.cells_kept},
                {"cells_changed", res.cells.size()},
                {"mean_abs_change", res.mean_abs_change},
                {"loss_before", res.loss_before},
                {"loss_after", res.loss_after},
                {"pixels_skipped", {{"emitter_objects", counts.skipped_object},
                                    {"metallic", counts.skipped_metallic},
                                    {"no_cache_neighbour", counts.no_cache},
                                    {"outside_grid", counts.outside_grid}}},
                {"emitter_objects", emitter_objects},
                {"response", scene.ldr ? options.response_name : "identity (HDR)"}};
  out.report["holdout"] = {{"enabled", options.holdout},
                           {"held_out_observations", guarded.split.held_out.size()},
                           {"reverted_objects", guarded.reverted_objects},
                           {"loss_input", guarded.holdout_loss_input},
                           {"loss_final", guarded.holdout_loss_final},
                           {"objects", guard_verdicts(guarded, scene.mesh.object_names, options.guard.margin, out.warnings)}};
  out.infos.push_back("refined " + std::to_string(res.cells_refined) + " of " + std::to_string(res.cells_seen) +
                      " cells seen (" + std::to_string(obs.size()) + " observations); mean |change| " +
                      std::to_string(res.mean_abs_change));

  auto& m = out.metrics;
  m["observations"] = double(obs.size());
  m["cells_seen"] = double(res.cells_seen);
  m["cells_refined"] = double(res.cells_refined);
  m["cells_kept"] = double(res.cells_kept);
  m["cells_changed"] = double(res.cells.size());
  m["mean_abs_change"] = res.mean_abs_change;
  m["loss_before"] = res.loss_before;
  m["loss_after"] = res.loss_after;
  m["holdout_observations"] = double(guarded.split.held_out.size());
  m["reverted_objects"] = double(guarded.reverted_objects);
  m["holdout_loss_input"] = guarded.holdout_loss_input;
  m["holdout_loss_final"] = guarded.holdout_loss_final;

  out.cells = std::move(guarded.result.cells);
  out.delta = std::move(guarded.result.delta);
  return out;
}

}  // namespace iif::ipt
