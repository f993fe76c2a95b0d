// fusion.render_maps with `base`: the parameter fit's field (a per-object transform of the fused
// field) and the fused field rendered in one pass must give, bit for bit, the maps that two
// renders from the same sub-pixel samples give; an unrelated base is rendered on its own.
#include <gtest/gtest.h>

#include "fusion/analytic_field_test_util.h"
#include "fusion/material_maps.h"
#include "fusion/material_render.h"
#include "iif/testing.h"
#include "ipt/constant_field_testing.h"
#include "ipt/per_object_field.h"
#include "ipt/refined_albedo_field.h"
#include "render/ray_scene.h"
#include "scene/scene.h"

namespace iif::ipt {
namespace {

using testing_util::plane_scene;  // 12 x 8 pixels: object 0 left of the seam at column 6, object 1 right of it
using testing_util::StripesField;

std::shared_ptr<const PerObjectFitField> fitted_over(std::shared_ptr<const MaterialField> base) {
  std::vector<double> t = FitParams::identity(2, MonotoneCrf()).object;
  t[16 + 0] = 1.5;    // object 1: red x 1.5 (clamped where it passes 1)
  t[16 + 13] = -0.1;  // roughness - 0.1
  t[14] = 0.5;        // object 0: metallic halved
  return std::make_shared<PerObjectFitField>(std::move(base), t);
}

void expect_same(const MaterialMaps& a, const MaterialMaps& b, const char* what) {
  ASSERT_EQ(a.views.size(), b.views.size()) << what;
  for (size_t v = 0; v < a.views.size(); ++v) {
    EXPECT_EQ(a.views[v].albedo.data, b.views[v].albedo.data) << what;
    EXPECT_EQ(a.views[v].roughness.data, b.views[v].roughness.data) << what;
    EXPECT_EQ(a.views[v].metallic.data, b.views[v].metallic.data) << what;
    EXPECT_EQ(a.views[v].albedo_scale.data, b.views[v].albedo_scale.data) << what;
  }
}

SubpixelSampling sixteen_samples(uint64_t seed) {
  SubpixelSampling sampling;
  sampling.spp = 16;
  sampling.seed = seed;
  return sampling;
}

// field's maps and its transform_base()'s from one pass; both must equal separate renders.
MaterialMaps one_pass(const MaterialField& field, const Scene& scene, const RayScene& rays,
                      const SubpixelSampling& sampling, MaterialMaps& base_maps, const MapRenderOptions& o = {}) {
  MaterialMaps maps = render_material_maps(field, scene, rays, sampling, &base_maps, o);
  expect_same(maps, render_material_maps(field, scene, rays, sampling, nullptr, o), "the transformed field's maps");
  expect_same(base_maps, render_material_maps(*field.transform_base(), scene, rays, sampling, nullptr, o),
              "the base's maps");
  return maps;
}

TEST(RenderMapsBase, OnePassEqualsTwoRendersFromTheSameSamples) {
  auto scene = plane_scene();
  RayScene rays(scene->mesh);
  auto base = std::make_shared<StripesField>();
  auto fit = fitted_over(base);
  const SubpixelSampling sampling = sixteen_samples(7);
  MaterialMaps base_maps;
  const MaterialMaps maps = one_pass(*fit, *scene, rays, sampling, base_maps);
  // The transform did act (object 1's red channel differs from the base's somewhere).
  EXPECT_NE(maps.views[0].albedo.data, base_maps.views[0].albedo.data);
  // Another seed gives other samples: the equality above is not that of a constant field.
  SubpixelSampling other = sampling;
  other.seed = 8;
  EXPECT_NE(render_material_maps(*base, *scene, rays, other).views[0].albedo.data, base_maps.views[0].albedo.data);
  EXPECT_THROW(render_material_maps(*base, *scene, rays, sampling, &base_maps), std::invalid_argument);
}

// With adaptive sampling (probes inside objects, the full samples at the seam and where the probes
// disagree; judged on the base's answers, so the transform and its base mark the same pixels) the
// one pass still equals two renders, and it differs from the non-adaptive maps (the probes did act).
TEST(RenderMapsBase, OnePassWithProbesEqualsTwoRenders) {
  auto scene = plane_scene();
  RayScene rays(scene->mesh);
  auto base = std::make_shared<StripesField>();
  auto fit = fitted_over(base);
  MapRenderOptions o;
  o.probe_spp = 4;
  o.probe_tolerance = 0.15f;  // some of the stripes' pixels are judged on their probes, some not
  MaterialMaps base_maps;
  const MaterialMaps maps = one_pass(*fit, *scene, rays, sixteen_samples(7), base_maps, o);
  EXPECT_NE(maps.views[0].albedo.data, render_material_maps(*fit, *scene, rays, sixteen_samples(7)).views[0].albedo.data);
}

// graphs/iif.json's chain where the refinement runs: per-cell corrections (two levels) over the fit over the
// fused field. Its transform_base() is the chain's root, so its maps and the root's come from one
// pass, bit for bit those of separate renders; each level of the chain did act.
TEST(RenderMapsBase, OnePassOverAChainOfTransforms) {
  auto scene = plane_scene();
  RayScene rays(scene->mesh);
  auto root = std::make_shared<StripesField>();
  auto fit = fitted_over(root);
  // Corrections on cells of 1 unit: object 0 at x in [-4, -3), object 1 at x in [1, 2).
  CellGrid grid;
  grid.origin = Vec3f(-8);
  grid.cell_size = 1;
  auto refined = [&](std::shared_ptr<const MaterialField> base, int32_t object, float x, Vec3f d) {
    uint64_t k;
    EXPECT_TRUE(grid.key(object, Vec3f(x, 0.5f, 3.0f), k));
    return std::make_shared<RefinedAlbedoField>(std::move(base), grid, std::vector<uint64_t>{k}, std::vector<Vec3f>{d});
  };
  auto coarse = refined(fit, 0, -3.5f, Vec3f(0.2f, -0.1f, 0.0f));
  auto fine = refined(coarse, 1, 1.5f, Vec3f(-0.3f, 0.0f, 0.25f));
  ASSERT_EQ(fine->transform_base(), root.get());
  ASSERT_EQ(coarse->transform_base(), root.get());
  const SubpixelSampling sampling = sixteen_samples(5);
  MaterialMaps root_maps;
  const MaterialMaps maps = one_pass(*fine, *scene, rays, sampling, root_maps);
  for (const MaterialField* below : {static_cast<const MaterialField*>(coarse.get()), static_cast<const MaterialField*>(fit.get())})
    EXPECT_NE(maps.views[0].albedo.data, render_material_maps(*below, *scene, rays, sampling).views[0].albedo.data);
  // A refinement over the root itself: the root is its base.
  auto direct = refined(root, 0, -3.5f, Vec3f(0.2f, 0.0f, 0.0f));
  EXPECT_EQ(direct->transform_base(), root.get());
  MaterialMaps root_again;
  one_pass(*direct, *scene, rays, sampling, root_again);
}

TEST(RenderMapsBase, NodeRendersAnUnrelatedBaseOnItsOwnAndNoneWithout) {
  const NodeDef& node = testing::builtin_node("fusion.render_maps");
  auto scene = plane_scene();
  auto stripes = std::make_shared<StripesField>();
  auto fit = fitted_over(stripes);
  auto run = [&](std::map<std::string, ValuePtr> in) {
    in["scene"] = scene;
    return testing::run_node(node, {}, in, /*seed=*/3);
  };
  auto one_pass = run({{"field", fit}, {"base", stripes}});
  auto fit_alone = run({{"field", fit}});
  auto stripes_alone = run({{"field", stripes}});
  expect_same(*one_pass.output_as<MaterialMaps>("maps"), *fit_alone.output_as<MaterialMaps>("maps"), "maps");
  expect_same(*one_pass.output_as<MaterialMaps>("base_maps"), *stripes_alone.output_as<MaterialMaps>("maps"),
              "base_maps");
  EXPECT_TRUE(fit_alone.output_as<MaterialMaps>("base_maps")->views.empty());
  // The scale heads are kept only when asked for (half the maps' memory otherwise), in both maps.
  EXPECT_TRUE(one_pass.output_as<MaterialMaps>("maps")->views[0].albedo_scale.empty());
  auto with_scales = testing::run_node(node, {{"scales", true}}, {{"field", fit}, {"base", stripes}, {"scene", scene}}, 3);
  for (const char* port : {"maps", "base_maps"}) {
    const ViewMaps& v = with_scales.output_as<MaterialMaps>(port)->views[0];
    ASSERT_FALSE(v.albedo_scale.empty()) << port;
    EXPECT_FLOAT_EQ(v.albedo_scale.at(6, 4, 0), 0.01f) << port;  // the test field's scale head, averaged
    EXPECT_EQ(v.albedo.data, one_pass.output_as<MaterialMaps>(port)->views[0].albedo.data) << port;
  }
  // A base the field does not transform (a constant field) is rendered on its own.
  auto constant = std::make_shared<test_support::ConstantField>();
  auto unrelated = run({{"field", fit}, {"base", constant}});
  expect_same(*unrelated.output_as<MaterialMaps>("maps"), *fit_alone.output_as<MaterialMaps>("maps"), "maps");
  expect_same(*unrelated.output_as<MaterialMaps>("base_maps"), *run({{"field", constant}}).output_as<MaterialMaps>("maps"),
              "an unrelated base");
}

}  // namespace
}  // namespace iif::ipt
