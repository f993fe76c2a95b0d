// Tests of the docs/method.md §11.2–11.3 material metrics: analytic PSNR/L2, the scaled and
// GT-affine variants, and SSIM against scikit-image's structural_similarity (independent
// implementation).
#include "eval/material_metrics.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <unistd.h>

#include "core/rng.h"
#include "eval/materials_eval.h"

namespace iif {
namespace {

// A textured, "photo-like" image: smooth shading, a few hard edges, fine noise.
Image textured(int w, int h, uint64_t seed, int channels = 3) {
  Image im(w, h, channels);
  Pcg32 rng(seed, 7);
  const float cx = 0.3f + 0.4f * rng.uniform(), cy = 0.3f + 0.4f * rng.uniform();
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < channels; ++c) {
        const float u = x / float(w), v = y / float(h);
        float val = 0.45f + 0.3f * std::sin(6.0f * u + c) * std::cos(4.0f * v);
        if ((u - cx) * (u - cx) + (v - cy) * (v - cy) < 0.04f) val = 0.1f + 0.2f * c;  // a disc
        if (((x / 9) + (y / 7)) % 5 == 0) val += 0.2f;                                 // stripes
        val += 0.05f * (rng.uniform() - 0.5f);
        im.at(x, y, c) = std::clamp(val, 0.0f, 1.0f);
      }
  return im;
}

TEST(MaterialMetrics, MseAndPsnrAnalytic) {
  Image a(8, 8, 3, 0.5f), b(8, 8, 3, 0.5f);
  EXPECT_EQ(mse(a, b), 0.0);
  EXPECT_EQ(psnr(a, b), kPsnrCap);
  for (float& v : b.data) v = 0.6f;  // uniform error 0.1 -> mse 0.01 -> 20 dB
  EXPECT_NEAR(mse(a, b), 0.01, 1e-7);
  EXPECT_NEAR(psnr(a, b), 20.0, 1e-5);
  b.at(0, 0, 0) = 0.5f;  // one of 192 values exact
  EXPECT_NEAR(mse(a, b), 0.01 * 191.0 / 192.0, 1e-7);
  EXPECT_THROW(mse(a, Image(4, 4, 3)), std::invalid_argument);
}

TEST(MaterialMetrics, QuantisationIsEightBit) {
  Image a(1, 1, 1, 0.5f);
  EXPECT_FLOAT_EQ(quantize_8bit(a).data[0], 128.0f / 255.0f);
  a.data[0] = 1.7f;
  EXPECT_FLOAT_EQ(quantize_8bit(a).data[0], 1.0f);
  a.data[0] = std::nanf("");
  EXPECT_FLOAT_EQ(quantize_8bit(a).data[0], 0.0f);
}

TEST(MaterialMetrics, SsimOfIdenticalIsOneAndDecreasesWithNoise) {
  Image a = quantize_8bit(textured(40, 32, 1));
  EXPECT_NEAR(ssim(a, a), 1.0, 1e-12);
  Image b = a;
  Pcg32 rng(3, 1);
  for (float& v : b.data) v = std::clamp(v + 0.1f * (rng.uniform() - 0.5f), 0.0f, 1.0f);
  Image c = a;
  for (float& v : c.data) v = std::clamp(v + 0.3f * (rng.uniform() - 0.5f), 0.0f, 1.0f);
  EXPECT_LT(ssim(a, b), 1.0);
  EXPECT_LT(ssim(a, c), ssim(a, b));
}

TEST(MaterialMetrics, ScaledMatchesChannelMeans) {
  Image truth = textured(16, 16, 5), pred = truth;
  for (size_t p = 0; p < pred.pixels(); ++p) {
    pred.data[p * 3] *= 0.5f;   // red at half
    pred.data[p * 3 + 2] *= 0.8f;
  }
  Image s = scale_to_truth(pred, truth);
  for (size_t i = 0; i < s.data.size(); ++i) EXPECT_NEAR(s.data[i], truth.data[i], 1e-5);
}

TEST(MaterialMetrics, GtAffineRecoversExactAffinePerObject) {
  // Two views, two objects; each object's prediction is an exact (different) affine image of GT
  // that stays inside [0, 1], so the fit must reproduce GT and PSNR hits the cap.
  const int W = 24, H = 20;
  std::vector<Image> truth, pred;
  std::vector<std::vector<int32_t>> objects;
  const float M[2][3][4] = {{{0.5f, 0.1f, 0.0f, 0.1f}, {0.0f, 0.6f, 0.1f, 0.05f}, {0.1f, 0.0f, 0.4f, 0.2f}},
                            {{0.3f, 0.0f, 0.0f, 0.3f}, {0.2f, 0.5f, 0.0f, 0.0f}, {0.0f, 0.1f, 0.7f, 0.1f}}};
  for (int v = 0; v < 2; ++v) {
    Image t = textured(W, H, 11 + v), p(W, H, 3);
    std::vector<int32_t> ids(size_t(W) * H);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        const int o = (x + v * 5 < W / 2) ? 0 : 1;
        ids[size_t(y) * W + x] = (y == 0) ? -1 : o;  // one background row
        // pred = M_o^{-1}-free construction: choose pred, define GT = M·pred + t.
        const Vec3f q = rgb_at(t, x, y);
        Vec3f g;
        for (int r = 0; r < 3; ++r) g[r] = M[o][r][0] * q.x + M[o][r][1] * q.y + M[o][r][2] * q.z + M[o][r][3];
        set_rgb(p, x, y, q);
        set_rgb(t, x, y, y == 0 ? Vec3f(0) : g);
        if (y == 0) set_rgb(p, x, y, Vec3f(0));
      }
    truth.push_back(t), pred.push_back(p), objects.push_back(ids);
  }
  const std::vector<const Image*> p = {&pred[0], &pred[1]}, t = {&truth[0], &truth[1]};
  const ObjectAffines affines = fit_object_affines(p, t, {&objects[0], &objects[1]});
  EXPECT_EQ(affines.weights.size(), 2u);
  for (int v = 0; v < 2; ++v) {
    const Image fitted = affines.apply(pred[v], &objects[v]);
    for (size_t i = 0; i < fitted.data.size(); ++i) ASSERT_NEAR(fitted.data[i], truth[v].data[i], 1e-4);
    EXPECT_GE(score(fitted, truth[v]).psnr, 60.0);
  }
  // A single affine for both objects cannot fit: clearly below.
  const ObjectAffines one = fit_object_affines(p, t, {nullptr, nullptr});
  EXPECT_LT(score(one.apply(pred[0], nullptr), truth[0]).psnr, 45.0);
  // An object the fit did not see is an error, not a silent 0.
  std::vector<int32_t> other(objects[0].size(), 7);
  EXPECT_THROW(affines.apply(pred[0], &other), std::invalid_argument);
}

TEST(MaterialMetrics, EvaluateMaterialsPublishesTheNames) {
  const Image albedo = textured(16, 16, 2), roughness = textured(16, 16, 3, 1), metallic(16, 16, 1, 0.0f),
              pred_metallic(16, 16, 1, 0.1f);
  std::vector<ViewMaterials> pred = {{&albedo, &roughness, &pred_metallic}};
  std::vector<ViewTruthMaterials> truth = {{&albedo, &roughness, &metallic, nullptr}};
  auto m = evaluate_materials(pred, truth);
  for (const char* name : {"albedo_psnr", "albedo_ssim", "albedo_l2", "albedo_scaled_psnr", "albedo_gt_affine_psnr",
                           "albedo_gt_affine_ssim", "roughness_l2", "metallic_l2"})
    EXPECT_TRUE(m.count(name)) << name;
  EXPECT_EQ(m["albedo_psnr"], kPsnrCap);
  EXPECT_EQ(m["albedo_l2"], 0.0);
  EXPECT_NEAR(m["metallic_l2"], std::pow(std::round(0.1 * 255) / 255, 2), 1e-9);
}

// The views are scored in parallel; the means do not depend on the thread count.
TEST(MaterialMetrics, EvaluateMaterialsIsTheSameOnOneThread) {
  std::vector<Image> albedo, truth_albedo, rough, truth_rough;
  std::vector<std::vector<int32_t>> ids;
  for (int v = 0; v < 6; ++v) {
    albedo.push_back(textured(24, 20, 10 + v));
    truth_albedo.push_back(textured(24, 20, 20 + v));
    rough.push_back(textured(24, 20, 30 + v, 1));
    truth_rough.push_back(textured(24, 20, 40 + v, 1));
    ids.emplace_back(24 * 20);
    for (size_t p = 0; p < ids.back().size(); ++p) ids.back()[p] = int32_t((p + v) % 3) - 1;  // -1: background
  }
  std::vector<ViewMaterials> pred;
  std::vector<ViewTruthMaterials> truth;
  for (int v = 0; v < 6; ++v) {
    pred.push_back({&albedo[v], &rough[v], nullptr});
    truth.push_back({&truth_albedo[v], &truth_rough[v], nullptr, &ids[v]});
  }
  const auto parallel = evaluate_materials(pred, truth);
  std::map<std::string, double> serial;
  tbb::task_arena(1).execute([&] { serial = evaluate_materials(pred, truth); });
  EXPECT_EQ(parallel, serial);
  EXPECT_EQ(parallel.count("metallic_l2"), 0u);  // no metallic maps: not scored
  EXPECT_LT(parallel.at("albedo_psnr"), parallel.at("albedo_gt_affine_psnr"));
}

// SSIM against scikit-image on textured images with realistic differences (blur, colour shift,
// noise), written by this test and read by /usr/bin/python3.
TEST(MaterialMetrics, SsimMatchesScikitImage) {
  if (std::system("/usr/bin/python3 -c 'import skimage.metrics, numpy' >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "/usr/bin/python3 lacks scikit-image";
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("iif_ssim_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const int W = 61, H = 47;
  Image a = quantize_8bit(textured(W, H, 21));
  Image b(W, H, 3);
  Pcg32 rng(9, 2);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      for (int c = 0; c < 3; ++c) {
        const int x1 = std::min(x + 1, W - 1);
        const float blurred = 0.5f * (a.at(x, y, c) + a.at(x1, y, c));
        b.at(x, y, c) = std::clamp(0.9f * blurred + 0.03f * c + 0.04f * (rng.uniform() - 0.5f), 0.0f, 1.0f);
      }
  b = quantize_8bit(b);
  auto dump = [&](const Image& im, const fs::path& p) {
    std::ofstream f(p, std::ios::binary);
    f.write(reinterpret_cast<const char*>(im.data.data()), std::streamsize(im.data.size() * sizeof(float)));
  };
  dump(a, dir / "a.f32");
  dump(b, dir / "b.f32");
  const std::string script =
      "import numpy as np, sys\n"
      "from skimage.metrics import structural_similarity as ssim\n"
      "a = np.fromfile(sys.argv[1], '<f4').reshape(" + std::to_string(H) + "," + std::to_string(W) + ",3).astype(np.float64)\n"
      "b = np.fromfile(sys.argv[2], '<f4').reshape(" + std::to_string(H) + "," + std::to_string(W) + ",3).astype(np.float64)\n"
      "print('%.10f' % ssim(a, b, channel_axis=2, gaussian_weights=True, sigma=1.5, use_sample_covariance=False, data_range=1.0))\n"
      "print('%.10f' % ssim(a[..., 0], b[..., 0], gaussian_weights=True, sigma=1.5, use_sample_covariance=False, data_range=1.0))\n";
  { std::ofstream(dir / "ref.py") << script; }
  const std::string cmd = "/usr/bin/python3 " + (dir / "ref.py").string() + " " + (dir / "a.f32").string() + " " +
                          (dir / "b.f32").string();
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(cmd.c_str(), "r"), pclose);
  ASSERT_TRUE(pipe);
  double ref_rgb = -1, ref_r = -1;
  ASSERT_EQ(std::fscanf(pipe.get(), "%lf %lf", &ref_rgb, &ref_r), 2);
  Image ar(W, H, 1), br(W, H, 1);
  for (size_t p = 0; p < ar.pixels(); ++p) ar.data[p] = a.data[p * 3], br.data[p] = b.data[p * 3];
  const double ours = ssim(a, b);
  EXPECT_GT(ours, 0.3);
  EXPECT_LT(ours, 0.99);
  EXPECT_NEAR(ours, ref_rgb, 1e-4);
  EXPECT_NEAR(ssim(ar, br), ref_r, 1e-4);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace iif
