// refine_albedo_with_cache (ipt/albedo_refine_pipeline.h) without a graph: the lit room of
// ipt/lit_room_testing.h, its transport cache, and an input field whose albedo is half the
// truth. The refinement brings the albedo back where the guard lets it, leaves the ceiling panel
// (an emitter) alone, checks exclude_views against the scene, and says so in report and metrics.
#include "ipt/albedo_refine_pipeline.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <stdexcept>

#include "ipt/lit_room_testing.h"
#include "ipt/transport_cache_build.h"

using namespace iif;
using namespace iif::ipt;

namespace {

struct RefineRoom {
  test_support::LitRoom room;
  std::shared_ptr<TransportCache> cache;
  // Half the true albedo: the per-cell corrections have something to put right.
  test_support::ConstantField half{test_support::constant_sample(test_support::kRoomMaterial.albedo * 0.5f,
                                                                 test_support::kRoomMaterial.roughness,
                                                                 test_support::kRoomMaterial.metallic)};
  RefineRoom() {
    TransportCacheBuildOptions co;
    co.sampling.diffuse_spp = 64;
    co.sampling.level_spp = {16, 16, 16, 32, 32, 16};
    co.reflection_samples = 16;
    cache = build_transport_cache(room.scene, room.gbuffers, *room.slf, room.truth, room.materials.get(), nullptr, co).cache;
  }
  AlbedoRefineResult refine(const AlbedoRefineOptions& o, bool with_emitters = true) const {
    return refine_albedo_with_cache(room.scene, room.gbuffers, *cache, half, MonotoneCrf(), with_emitters ? &room.truth : nullptr, o);
  }
};

const RefineRoom& refine_room() {
  static const RefineRoom r;  // path tracing and the cache once for every test of the file
  return r;
}

AlbedoRefineOptions coarse() {
  AlbedoRefineOptions o;
  o.resolution = 8;  // cells of 1 (the room is 8 long): most see a few dozen of the 48 x 36 views' pixels
  return o;
}

bool has_cell_of(const AlbedoRefineResult& r, int32_t object) {
  for (uint64_t c : r.cells)
    if (CellGrid::object_of(c) == object) return true;
  return false;
}

}  // namespace

// The panel holds the emitter triangles: its pixels are Le, which the cache model of a
// non-emitter lacks, so it is named and keeps the input albedo. (Without the emitters the
// room's cache happens to protect it too: it has no training pixel on the panel.)
TEST(AlbedoRefinePipeline, LeavesTheEmitterObjectAtTheInputValue) {
  const RefineRoom& f = refine_room();
  AlbedoRefineOptions o = coarse();
  o.holdout = false;  // no verdicts: what the refinement does to every object is seen
  const AlbedoRefineResult r = f.refine(o);
  ASSERT_EQ(r.report["emitter_objects"].size(), 1u);
  EXPECT_EQ(r.report["emitter_objects"][0], "object 1 (object1)");
  EXPECT_GT(r.report["pixels_skipped"]["emitter_objects"].get<size_t>(), 0u);
  EXPECT_FALSE(has_cell_of(r, test_support::kPanel));
  EXPECT_TRUE(has_cell_of(r, 0));  // the shell

  const AlbedoRefineResult without = f.refine(o, false);
  EXPECT_TRUE(without.report["emitter_objects"].empty());
  EXPECT_EQ(without.report["pixels_skipped"]["emitter_objects"], 0);
}

// Read as LDR at an exposure that clips the panel, the panel's radiance is only bounded below:
// the refinement keeps its input and says which emitter is why; skip_clipped_lighting false
// refines anyway. (The gate reads the images and the emitters only: the HDR cache serves.)
TEST(AlbedoRefinePipeline, SkipsWhenAnEmittersPixelsAreClipped) {
  const RefineRoom& f = refine_room();
  const auto ldr_scene = test_support::ldr_copy(f.room);
  const Scene& ldr = *ldr_scene;
  AlbedoRefineOptions o = coarse();
  o.holdout = false;
  const AlbedoRefineResult r =
      refine_albedo_with_cache(ldr, f.room.gbuffers, *f.cache, f.half, MonotoneCrf(), &f.room.truth, o);
  EXPECT_NE(r.skipped.find("object1"), std::string::npos) << r.skipped;
  EXPECT_TRUE(r.cells.empty());
  EXPECT_EQ(r.metrics.at("clipped_emitters"), 1);
  ASSERT_EQ(r.report["clipped_emitters"].size(), 1u);
  EXPECT_EQ(r.report["clipped_emitters"][0]["object"], "object1");

  o.skip_clipped_lighting = false;
  const AlbedoRefineResult forced =
      refine_albedo_with_cache(ldr, f.room.gbuffers, *f.cache, f.half, MonotoneCrf(), &f.room.truth, o);
  EXPECT_TRUE(forced.skipped.empty());
  EXPECT_FALSE(forced.cells.empty());
  // HDR input (the room as rendered) is never skipped.
  EXPECT_TRUE(f.refine(coarse()).skipped.empty());
}

TEST(AlbedoRefinePipeline, ExcludeViewsNamesTheEntryAndTheValidRange) {
  const RefineRoom& f = refine_room();
  auto message = [&](nlohmann::json exclude) -> std::string {
    AlbedoRefineOptions o = coarse();
    o.exclude_views = std::move(exclude);
    try {
      f.refine(o);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_EQ(message(nlohmann::json::array({0, 3})), "exclude_views: 3 is not a view index in [0, 3)");  // the room has 3 views
  EXPECT_EQ(message(nlohmann::json::array({-1})), "exclude_views: -1 is not a view index in [0, 3)");
  EXPECT_EQ(message(nlohmann::json::array({1.5})), "exclude_views: 1.5 is not a view index in [0, 3)");
  EXPECT_EQ(message(nlohmann::json::array({"1"})), "exclude_views: \"1\" is not a view index in [0, 3)");
  EXPECT_EQ(message(2), "exclude_views: expected an array of view indices");

  // A valid entry drops that view's pixels and nothing else.
  AlbedoRefineOptions o = coarse();
  o.holdout = false;
  const double all = f.refine(o).metrics.at("observations");
  double sum_alone = 0;
  for (int keep = 0; keep < 3; ++keep) {
    o.exclude_views = nlohmann::json::array();
    for (int v = 0; v < 3; ++v)
      if (v != keep) o.exclude_views.push_back(v);
    sum_alone += f.refine(o).metrics.at("observations");
  }
  EXPECT_GT(all, 0);
  EXPECT_EQ(sum_alone, all);
}

// The metrics the node publishes (it adds seconds), each equal to its report entry.
TEST(AlbedoRefinePipeline, MetricsAreTheNodesAndAgreeWithTheReport) {
  const RefineRoom& f = refine_room();
  const AlbedoRefineResult r = f.refine(coarse());
  std::set<std::string> names;
  for (const auto& [name, value] : r.metrics) names.insert(name);
  const std::set<std::string> expected{"observations",       "cells_seen",         "cells_refined",    "cells_kept",
                                       "cells_changed",      "mean_abs_change",    "loss_before",      "loss_after",
                                       "holdout_observations", "reverted_objects", "holdout_loss_input",
                                       "holdout_loss_final"};
  EXPECT_EQ(names, expected);
  for (const char* key : {"observations", "cells_seen", "cells_refined", "cells_kept", "cells_changed", "mean_abs_change",
                          "loss_before", "loss_after"})
    EXPECT_EQ(r.metrics.at(key), r.report[key].get<double>()) << key;
  EXPECT_EQ(r.metrics.at("holdout_observations"), r.report["holdout"]["held_out_observations"].get<double>());
  EXPECT_EQ(r.metrics.at("reverted_objects"), r.report["holdout"]["reverted_objects"].get<double>());
  EXPECT_EQ(r.metrics.at("cells_changed"), double(r.cells.size()));
  ASSERT_EQ(r.cells.size(), r.delta.size());
  EXPECT_EQ(r.report["response"], "identity (HDR)");  // HDR room, whatever response_name says
  ASSERT_EQ(r.infos.size(), 1u);
  EXPECT_EQ(r.infos[0].rfind("refined ", 0), 0u);
}

// Above max_observations the seeded subset shrinks to about that many, and an info says so; at or
// below it nothing changes.
TEST(AlbedoRefinePipeline, AnObservationBudgetSubsamplesThePixels) {
  const RefineRoom& f = refine_room();
  const AlbedoRefineResult all = f.refine(coarse());
  const double n = all.metrics.at("observations");
  ASSERT_GT(n, 1000);
  AlbedoRefineOptions o = coarse();
  o.max_observations = size_t(n / 4);
  const AlbedoRefineResult capped = f.refine(o);
  EXPECT_NEAR(capped.metrics.at("observations"), n / 4, 0.1 * n / 4);
  ASSERT_EQ(capped.infos.size(), 2u);
  EXPECT_EQ(capped.infos[0].rfind("observation budget: ", 0), 0u) << capped.infos[0];
  EXPECT_FALSE(has_cell_of(capped, test_support::kPanel));  // the rest of the node is the same
  o.max_observations = size_t(1) << 30;
  const AlbedoRefineResult roomy = f.refine(o);
  EXPECT_EQ(roomy.metrics.at("observations"), n);
  EXPECT_EQ(roomy.cells, all.cells);
  EXPECT_EQ(roomy.infos.size(), 1u);
}

// Holdout off: no split, no verdicts, every correction kept. On: some observations are held
// out, and the shell, whose albedo really is off by half, keeps its corrections, which lower
// its held-out error.
TEST(AlbedoRefinePipeline, HoldoutOffKeepsEverythingOnJudgesEachObject) {
  const RefineRoom& f = refine_room();
  AlbedoRefineOptions o = coarse();
  o.holdout = false;
  const AlbedoRefineResult off = f.refine(o);
  EXPECT_EQ(off.report["holdout"]["enabled"], false);
  EXPECT_EQ(off.metrics.at("holdout_observations"), 0);
  EXPECT_EQ(off.metrics.at("reverted_objects"), 0);
  EXPECT_TRUE(off.report["holdout"]["objects"].empty());
  EXPECT_TRUE(off.warnings.empty());
  EXPECT_LT(off.metrics.at("loss_after"), 0.5 * off.metrics.at("loss_before"));
  // The shell's cells get back most of the half of the albedo the input lacks (on average: the
  // prior shrinks each correction toward the input, most in the cells few pixels see).
  Vec3f shell_delta(0);
  size_t shell_cells = 0;
  for (size_t k = 0; k < off.cells.size(); ++k)
    if (CellGrid::object_of(off.cells[k]) == 0) shell_delta += off.delta[k], ++shell_cells;
  ASSERT_GT(shell_cells, 0u);
  for (int c = 0; c < 3; ++c) {
    const float ratio = shell_delta[c] / float(shell_cells) / (0.5f * test_support::kRoomMaterial.albedo[c]);
    EXPECT_GT(ratio, 0.65f) << "channel " << c;  // 0.77, 0.81, 0.84 when written
    EXPECT_LT(ratio, 1.1f) << "channel " << c;
  }

  o.holdout = true;
  const AlbedoRefineResult on = f.refine(o);
  EXPECT_EQ(on.report["holdout"]["enabled"], true);
  EXPECT_GT(on.metrics.at("holdout_observations"), 0);
  EXPECT_EQ(on.metrics.at("observations"), off.metrics.at("observations"));  // the same pixels, split
  EXPECT_LT(on.metrics.at("holdout_loss_final"), on.metrics.at("holdout_loss_input"));
  const auto& objects = on.report["holdout"]["objects"];
  ASSERT_FALSE(objects.empty());
  EXPECT_EQ(objects[0]["object"], 0);
  EXPECT_EQ(objects[0]["guard"], "refined");
  EXPECT_EQ(objects[0]["holdout_mode"], "pixels");  // 3 views: stride 8 holds out none of them
  EXPECT_TRUE(has_cell_of(on, 0));
  EXPECT_EQ(on.warnings.size(), size_t(on.metrics.at("reverted_objects")));
  // An object whose changed cells no held-out observation sees is reverted too: nothing shows
  // that its corrections help.
  for (const auto& v : objects)
    if (v["guard"] == "no pixels") {
      const std::string want = v["name"].get<std::string>() + ": no held-out observation sees the cells its refinement changed; its " +
                               std::to_string(v["cells"].get<size_t>()) + " cells keep the input albedo";
      EXPECT_NE(std::find(on.warnings.begin(), on.warnings.end(), want), on.warnings.end()) << want;
    }
}

// A margin of 1 asks the corrections to remove all the held-out error: no object can, so every
// object with corrections goes back to the input value, each with a warning naming it.
TEST(AlbedoRefinePipeline, AnObjectTheGuardRevertsIsNamedInAWarning) {
  const RefineRoom& f = refine_room();
  AlbedoRefineOptions o = coarse();
  o.guard.margin = 1;
  const AlbedoRefineResult r = f.refine(o);
  EXPECT_TRUE(r.cells.empty());
  EXPECT_EQ(r.metrics.at("cells_changed"), 0);
  const auto& objects = r.report["holdout"]["objects"];
  ASSERT_FALSE(objects.empty());
  EXPECT_EQ(r.metrics.at("reverted_objects"), double(objects.size()));
  ASSERT_EQ(r.warnings.size(), objects.size());
  EXPECT_EQ(objects[0]["guard"], "reverted");
  EXPECT_EQ(r.warnings[0].rfind("object 0 (object0): its refinement does not lower the held-out error by 100% (", 0), 0u)
      << r.warnings[0];
  const std::string cells = "; its " + std::to_string(objects[0]["cells"].get<size_t>()) + " cells keep the input albedo";
  EXPECT_EQ(r.warnings[0].substr(r.warnings[0].size() - cells.size()), cells);
  EXPECT_EQ(r.metrics.at("holdout_loss_final"), r.metrics.at("holdout_loss_input"));
}
