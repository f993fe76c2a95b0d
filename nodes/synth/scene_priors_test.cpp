// write_scene_priors: a new prior version written into an existing scene from its ground truth
// on disk matches what the generator wrote while rendering (up to the EXRs' half precision).
#include "synth/scene_priors.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>

#include "core/image_io.h"

namespace iif::synth {
namespace {
namespace fs = std::filesystem;

class TinySceneForPriors : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("iif-scene-priors-test-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    make_scene("tiny", dir_, 0);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static fs::path png(const std::string& version, const char* group, int v, int k) {
    char b[64];
    std::snprintf(b, sizeof b, "%03d_0001_%03d.png", v, k);
    return dir_ / "1_single_view_prediction" / version / group / b;
  }
  static inline fs::path dir_;
};

TEST_F(TinySceneForPriors, RewritingTheDefaultVersionReproducesTheGeneratorsCandidates) {
  PriorSimOptions o;  // what make_scene used (seed 0)
  ScenePriorsReport r = write_scene_priors(dir_, "again", o);
  const RoomPreset P = preset_by_name("tiny");
  ASSERT_EQ(r.views, P.views);
  ASSERT_EQ(r.K, o.K);
  size_t bytes = 0, equal = 0;
  double abs_sum = 0;
  for (int v = 0; v < P.views; ++v)
    for (int k = 0; k < o.K; k += 5)
      for (const char* g : {"albedo", "roughness", "metallic"}) {
        ImageU8 a = read_image_u8(png("simulated", g, v, k)), b = read_image_u8(png("again", g, v, k));
        ASSERT_EQ(a.data.size(), b.data.size());
        for (size_t i = 0; i < a.data.size(); ++i) {
          ++bytes;
          equal += a.data[i] == b.data[i];
          abs_sum += std::abs(int(a.data[i]) - int(b.data[i]));
        }
      }
  // Only half-float rounding of the stored maps and the emitter mask (Emit > 0 instead of the
  // pixel-centre hit) differ.
  EXPECT_GT(double(equal) / double(bytes), 0.9);
  EXPECT_LT(abs_sum / double(bytes), 0.5);
  EXPECT_TRUE(fs::exists(dir_ / "1_single_view_prediction/again/prior_options.json"));
  std::ifstream f(dir_ / "1_single_view_prediction/again/prior_options.json");
  nlohmann::json j = nlohmann::json::parse(f);
  EXPECT_EQ(j["options"]["K"].get<int>(), o.K);
  EXPECT_FLOAT_EQ(j["options"]["scale_sigma"].get<float>(), o.scale_sigma);
  EXPECT_NEAR(j["calibration"]["candidate0_psnr"].get<double>(), r.candidate0_psnr, 1e-9);
}

TEST_F(TinySceneForPriors, IdealVersionIsTheQuantisedGroundTruth) {
  PriorSimOptions o = PriorSimOptions::none();
  o.K = 2;
  write_scene_priors(dir_, "ideal", o);
  for (int v = 0; v < 2; ++v) {
    ViewTruthFiles t = read_view_truth(dir_, v);
    for (int k = 0; k < 2; ++k) {
      ImageU8 a = read_image_u8(png("ideal", "albedo", v, k));
      ASSERT_EQ(a.data.size(), t.albedo.data.size());
      for (size_t i = 0; i < a.data.size(); ++i) ASSERT_EQ(a.data[i], quantize8(t.albedo.data[i]));
      ImageU8 r = read_image_u8(png("ideal", "roughness", v, k));
      for (size_t i = 0; i < t.roughness.data.size(); ++i) ASSERT_EQ(r.data[i], quantize8(t.roughness.data[i]));
    }
  }
  EXPECT_FALSE(fs::exists(png("ideal", "albedo", 0, 2)));
}

TEST_F(TinySceneForPriors, UnderTrainWritesThePublishedLayoutWithTheSameCandidates) {
  PriorSimOptions o;
  o.K = 2;
  write_scene_priors(dir_, "top", o);
  ScenePriorsReport r = write_scene_priors(dir_, "nested", o, {}, "train");
  EXPECT_EQ(r.K, 2);
  EXPECT_FALSE(fs::exists(dir_ / "1_single_view_prediction/nested"));
  EXPECT_TRUE(fs::exists(dir_ / "train/1_single_view_prediction/nested/prior_options.json"));
  for (const char* g : {"albedo", "roughness", "metallic"})
    for (int k = 0; k < 2; ++k) {
      fs::path nested = dir_ / "train" / png("nested", g, 0, k).lexically_relative(dir_);
      ASSERT_TRUE(fs::exists(nested)) << nested;
      // only the folder differs: the same options and seed give byte-identical candidates
      EXPECT_EQ(read_image_u8(nested).data, read_image_u8(png("top", g, 0, k)).data);
    }
  EXPECT_FALSE(fs::exists(dir_ / "train/1_single_view_prediction/nested/albedo/000_0001_002.png"));
  EXPECT_THROW(write_scene_priors(dir_, "x", o, {}, "../outside"), std::invalid_argument);
  EXPECT_THROW(write_scene_priors(dir_, "x", o, {}, "/tmp/abs"), std::invalid_argument);
  EXPECT_FALSE(fs::exists(dir_.parent_path() / "outside"));
}

TEST_F(TinySceneForPriors, RejectsBadVersionNamesAndScenesWithoutGroundTruth) {
  EXPECT_THROW(write_scene_priors(dir_, "../escape", PriorSimOptions()), std::invalid_argument);
  EXPECT_THROW(write_scene_priors(dir_, "", PriorSimOptions()), std::invalid_argument);
  EXPECT_THROW(write_scene_priors(dir_ / "no-such-scene", "x", PriorSimOptions()), std::runtime_error);
}

}  // namespace
}  // namespace iif::synth
