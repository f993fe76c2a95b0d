#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>

#include "core/image_io.h"
#include "eval/material_metrics.h"
#include "eval/render_metrics.h"
#include "iif/testing.h"
#include "iif/values.h"
#include "scene/scene.h"

namespace iif {
namespace {

// One 16 x 12 LDR view, exposure 2, a gamma-2.2 true response; its input is the LDR of `radiance`.
std::shared_ptr<Scene> one_view_scene(const Image& radiance) {
  auto s = std::make_shared<Scene>();
  s->ldr = true;
  for (int c = 0; c < 3; ++c)
    for (int i = 0; i < 1024; ++i) s->truth_crf.curve[c].push_back(std::pow(float(i) / 1023.0f, 1.0f / 2.2f));
  View v;
  v.name = "000";
  v.exposure = 2.0f;
  v.image = ldr_from_radiance(radiance, v.exposure, s->truth_crf);
  v.camera.width = radiance.width;
  v.camera.height = radiance.height;
  s->views.push_back(v);
  return s;
}

Image ramp(float scale) {
  Image img(16, 12, 3);
  for (int y = 0; y < 12; ++y)
    for (int x = 0; x < 16; ++x) set_rgb(img, x, y, Vec3f(0.01f * float(x + 1), 0.015f * float(y + 1), 0.1f) * scale);
  return img;
}

std::shared_ptr<Tensor> stack(const Image& img) {
  std::vector<float> data(img.data.begin(), img.data.end());
  return std::make_shared<Tensor>(std::vector<int64_t>{1, img.height, img.width, 3}, std::move(data));
}

TEST(CompareInput, ScoresFramesThroughTheResponseLikeTheReRender) {
  const Image truth = ramp(1.0f);
  auto scene = one_view_scene(truth);
  const NodeDef& node = testing::builtin_node("relight.compare_input");
  // The radiance the input was made from scores the PSNR cap.
  auto same = testing::run_node(node, {{"views", {0}}}, {{"scene", scene}, {"frames", stack(truth)}});
  EXPECT_GE(same.metrics.at("rgb_ldr_psnr"), 99.0);
  // 10 % brighter radiance: the same number as the protocol's own functions give.
  const Image brighter = ramp(1.1f);
  auto run = testing::run_node(node, {{"views", {0}}}, {{"scene", scene}, {"frames", stack(brighter)}});
  const double expect = score(ldr_from_radiance(brighter, 2.0f, scene->truth_crf), scene->views[0].image).psnr;
  EXPECT_NEAR(run.metrics.at("rgb_ldr_psnr"), expect, 1e-9);
  EXPECT_LT(run.metrics.at("rgb_ldr_psnr"), 60.0);
}

TEST(CompareInput, TwoIndependentRendersGiveTheDebiasedScores) {
  const Image truth = ramp(1.0f);
  auto scene = one_view_scene(truth);
  const NodeDef& node = testing::builtin_node("relight.compare_input");
  // Two frames whose noise is opposite in sign: the debiased score is score_debiased's, and it
  // differs from the plain score of the first frame.
  Image a = ramp(1.05f), b = ramp(1.05f);
  for (size_t i = 0; i < a.data.size(); ++i) {
    const float n = (i % 2 ? 0.03f : -0.03f);
    a.data[i] += n;
    b.data[i] -= n;
  }
  auto run = testing::run_node(node, {{"views", {0}}}, {{"scene", scene}, {"frames", stack(a)}, {"frames_b", stack(b)}});
  const CrfTable& crf = scene->truth_crf;
  const ImageScores expect =
      score_debiased(ldr_from_radiance(a, 2.0f, crf), ldr_from_radiance(b, 2.0f, crf), scene->views[0].image);
  EXPECT_NEAR(run.metrics.at("rgb_ldr_psnr"), expect.psnr, 1e-9);
  EXPECT_NEAR(run.metrics.at("rgb_ldr_ssim"), expect.ssim, 1e-9);
  EXPECT_GT(run.metrics.at("rgb_ldr_psnr"), score(ldr_from_radiance(a, 2.0f, crf), scene->views[0].image).psnr);
  Image small(12, 12, 3, 0.1f);
  EXPECT_THROW(testing::run_node(node, {{"views", {0}}}, {{"scene", scene}, {"frames", stack(a)}, {"frames_b", stack(small)}}),
               NodeError);
}

TEST(CompareInput, FourIndependentRendersGiveTheJackknifeScores) {
  const Image truth = ramp(1.0f);
  auto scene = one_view_scene(truth);
  const NodeDef& node = testing::builtin_node("relight.compare_input");
  std::vector<Image> parts(4, ramp(1.05f));
  for (size_t k = 0; k < parts.size(); ++k)
    for (size_t i = 0; i < parts[k].data.size(); ++i) parts[k].data[i] += 0.02f * float(int((i * 7 + k * 3) % 5) - 2);
  auto run = testing::run_node(node, {{"views", {0}}},
                               {{"scene", scene}, {"frames", stack(parts[0])}, {"frames_b", stack(parts[1])},
                                {"frames_c", stack(parts[2])}, {"frames_d", stack(parts[3])}});
  const CrfTable& crf = scene->truth_crf;
  const auto ldr = [&](const Image& radiance) { return ldr_from_radiance(radiance, 2.0f, crf); };
  const ImageScores expect = score_render_parts(parts, ldr, scene->views[0].image);
  EXPECT_NEAR(run.metrics.at("rgb_ldr_psnr"), expect.psnr, 1e-9);
  EXPECT_NEAR(run.metrics.at("rgb_ldr_ssim"), expect.ssim, 1e-9);
  // Not the two-halves score of the same renders: the curve's bias is corrected.
  EXPECT_NE(expect.psnr, score_debiased(ldr(parts[0]), ldr(parts[2]), scene->views[0].image).psnr);
  // Three renders, or c and d without b, are not a set the scores are defined for.
  EXPECT_THROW(testing::run_node(node, {{"views", {0}}},
                                 {{"scene", scene}, {"frames", stack(parts[0])}, {"frames_b", stack(parts[1])},
                                  {"frames_c", stack(parts[2])}}),
               NodeError);
  EXPECT_THROW(testing::run_node(node, {{"views", {0}}},
                                 {{"scene", scene}, {"frames", stack(parts[0])}, {"frames_c", stack(parts[2])},
                                  {"frames_d", stack(parts[3])}}),
               NodeError);
}

TEST(ScoreRenderParts, OneTwoOrFourParts) {
  const Image truth = ramp(1.0f);
  const auto same = [](const Image& im) { return im; };
  const Image a = ramp(1.1f), b = ramp(0.95f);
  EXPECT_DOUBLE_EQ(score_render_parts({a}, same, truth).psnr, score(a, truth).psnr);
  EXPECT_DOUBLE_EQ(score_render_parts({a, b}, same, truth).psnr, score_debiased(a, b, truth).psnr);
  // With the identity as the compared map the jackknife changes nothing: 2 m - (p + q)/2 = m.
  const Image m = [&] {
    Image out = a;
    for (size_t i = 0; i < out.data.size(); ++i) out.data[i] = 0.5f * (a.data[i] + b.data[i]);
    return out;
  }();
  EXPECT_NEAR(score_render_parts({a, b, b, a}, same, truth).l2, score_debiased_estimates(m, m, truth).l2, 1e-9);
  EXPECT_THROW(score_render_parts({a, b, a}, same, truth), std::invalid_argument);
}

TEST(CompareInput, WrongStackOrNoResponseIsANodeError) {
  auto scene = one_view_scene(ramp(1.0f));
  const NodeDef& node = testing::builtin_node("relight.compare_input");
  Image small(12, 12, 3, 0.1f);
  EXPECT_THROW(testing::run_node(node, {{"views", {0}}}, {{"scene", scene}, {"frames", stack(small)}}), NodeError);
  auto no_truth = one_view_scene(ramp(1.0f));
  no_truth->truth_crf = CrfTable{};
  EXPECT_THROW(testing::run_node(node, {{"views", {0}}}, {{"scene", no_truth}, {"frames", stack(ramp(1.0f))}}), NodeError);
}

// relight.reference_frames reads another renderer's frames into the stack compare_input scores.
TEST(ReferenceFrames, ReadsTheViewsFramesAndNamesABadFile) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("iif_reference_frames_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const Image truth = ramp(1.0f);
  write_image(dir / "000.exr", truth);
  auto scene = one_view_scene(truth);
  const NodeDef& node = testing::builtin_node("relight.reference_frames");
  auto r = testing::run_node(node, {{"views", {0}}, {"folder", dir.string()}}, {{"scene", scene}});
  auto frames = std::dynamic_pointer_cast<const Tensor>(r.outputs.at("images"));
  ASSERT_TRUE(frames);
  EXPECT_EQ(frames->shape, (std::vector<int64_t>{1, 12, 16, 3}));
  for (size_t i = 0; i < truth.data.size(); ++i) EXPECT_NEAR(frames->data[i], truth.data[i], 1e-3f * truth.data[i]);
  // Scored like any frame: the input's own radiance gives the PSNR cap.
  auto score = testing::run_node(testing::builtin_node("relight.compare_input"), {{"views", {0}}},
                                 {{"scene", scene}, {"frames", frames}});
  EXPECT_GE(score.metrics.at("rgb_ldr_psnr"), 50.0);
  // A frame of the wrong size, or none, is an error naming the file.
  write_image(dir / "000.exr", Image(8, 8, 3, 0.5f));
  try {
    testing::run_node(node, {{"views", {0}}, {"folder", dir.string()}}, {{"scene", scene}});
    ADD_FAILURE() << "accepted a mis-sized frame";
  } catch (const NodeError& e) {
    EXPECT_NE(std::string(e.what()).find("000.exr"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
  EXPECT_THROW(testing::run_node(node, {{"views", {0}}, {"folder", dir.string()}}, {{"scene", scene}}), NodeError);
}

}  // namespace
}  // namespace iif
