// Candidate import from the published layout: bytes as stored, first K in sorted order,
// resizing, and the errors a user meets (missing folder, too few files).
#include "fusion/candidate_import.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <unistd.h>

#include "core/image_io.h"

namespace iif {
namespace {
namespace fs = std::filesystem;

struct TempScene {
  fs::path dir = fs::temp_directory_path() / ("iif_cand_test_" + std::to_string(::getpid()) + "_" +
                                              ::testing::UnitTest::GetInstance()->current_test_info()->name());
  TempScene() { fs::create_directories(dir); }
  ~TempScene() { fs::remove_all(dir); }
  // Writes candidate k of view `name`: albedo (r, g, b) = (k, 10 + k, 20 + k), roughness 100 + k,
  // metallic 200 + k, as w x h files.
  void write(const std::string& version, const std::string& name, int k, int w, int h,
             const std::string& root = "1_single_view_prediction") {
    const fs::path base = dir / root / version;
    char suffix[16];
    std::snprintf(suffix, sizeof suffix, "_%03d.png", k);
    ImageU8 al(w, h, 3), r(w, h, 1), m(w, h, 1);
    for (size_t p = 0; p < al.pixels(); ++p) {
      al.data[p * 3] = uint8_t(k), al.data[p * 3 + 1] = uint8_t(10 + k), al.data[p * 3 + 2] = uint8_t(20 + k);
      r.data[p] = uint8_t(100 + k), m.data[p] = uint8_t(200 + k);
    }
    write_image_u8(base / "albedo" / (name + suffix), al);
    write_image_u8(base / "roughness" / (name + suffix), r);
    write_image_u8(base / "metallic" / (name + suffix), m);
  }
};

TEST(CandidateImport, ReadsFirstKInSortedOrder) {
  TempScene t;
  for (int k = 0; k < 4; ++k) t.write("rgbx", "000_0001", k, 6, 4);
  for (int k = 0; k < 4; ++k) t.write("rgbx", "001_0001", 3 - k, 6, 4);  // written out of order
  auto c = import_candidates(t.dir, "rgbx", {{"000_0001", 6, 4}, {"001_0001", 6, 4}}, 3);
  ASSERT_EQ(c->K, 3);
  ASSERT_EQ(c->views.size(), 2u);
  for (int v = 0; v < 2; ++v)
    for (int k = 0; k < 3; ++k) {
      const uint8_t* p = c->pixel(v, k, 5, 3);
      EXPECT_EQ(p[0], k);
      EXPECT_EQ(p[1], 10 + k);
      EXPECT_EQ(p[2], 20 + k);
      EXPECT_EQ(p[3], 100 + k);
      EXPECT_EQ(p[4], 200 + k);
    }
  // "auto" finds the only version folder
  EXPECT_EQ(import_candidates(t.dir, "auto", {{"000_0001", 6, 4}}, 1)->views[0].data, 
            std::vector<uint8_t>(import_candidates(t.dir, "rgbx", {{"000_0001", 6, 4}}, 1)->views[0].data));
}

// A skipped view (an exposure bracket) reads no file, so it needs none, and gets an empty entry.
TEST(CandidateImport, ASkippedViewNeedsNoFilesAndHasNoCandidates) {
  TempScene t;
  for (int k = 0; k < 2; ++k) t.write("rgbx", "000_0001", k, 6, 4);
  auto c = import_candidates(t.dir, "rgbx", {{"000_0001", 6, 4}, {"001_0001", 6, 4, /*skip=*/true}}, 2);
  ASSERT_EQ(c->views.size(), 2u);
  EXPECT_TRUE(c->has_view(0));
  EXPECT_FALSE(c->has_view(1));
  EXPECT_EQ(c->views[1].width, 0);
  EXPECT_TRUE(c->views[1].data.empty());
  EXPECT_EQ(c->pixel(0, 1, 5, 3)[0], 1);
  // Not skipped, the same missing files are an error naming the view.
  try {
    import_candidates(t.dir, "rgbx", {{"000_0001", 6, 4}, {"001_0001", 6, 4}}, 2);
    FAIL() << "a view without files was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("001_0001"), std::string::npos) << e.what();
  }
}

// The published IIF pipeline writes its predictions under train/; FIPT-style scenes and our
// generator at the scene root. Either is found; both at once is ambiguous.
TEST(CandidateImport, FindsTheTrainLayoutAndRefusesTwoLayouts) {
  TempScene t;
  t.write("v2_rgbx", "000_0001", 0, 6, 4, "train/1_single_view_prediction");
  EXPECT_EQ(candidate_folder(t.dir, "auto"), t.dir / "train/1_single_view_prediction/v2_rgbx");
  EXPECT_EQ(import_candidates(t.dir, "auto", {{"000_0001", 6, 4}}, 1)->views[0].data[3], 100);
  t.write("v2_rgbx", "000_0001", 0, 6, 4);
  try {
    candidate_folder(t.dir, "auto");
    ADD_FAILURE() << "accepted two layouts";
  } catch (const std::runtime_error& e) {
    std::string m = e.what();
    EXPECT_NE(m.find("train/1_single_view_prediction"), std::string::npos) << m;
    EXPECT_NE(m.find("candidates.path"), std::string::npos) << m;
  }
}

// "auto" must not pick one of several versions (an `ideal` folder would sort first and the
// truth be fused without a word): the error lists them and says how to choose.
TEST(CandidateImport, AutoRefusesSeveralVersionsAndListsThem) {
  TempScene t;
  t.write("simulated", "000_0001", 0, 6, 4);
  t.write("ideal", "000_0001", 1, 6, 4);
  try {
    candidate_folder(t.dir, "auto");
    ADD_FAILURE() << "auto picked one of two versions";
  } catch (const std::runtime_error& e) {
    std::string m = e.what();
    EXPECT_NE(m.find("ideal, simulated"), std::string::npos) << m;
    EXPECT_NE(m.find("--set candidates.version=NAME"), std::string::npos) << m;
  }
  EXPECT_EQ(candidate_folder(t.dir, "ideal"), t.dir / "1_single_view_prediction/ideal");
  EXPECT_THROW(candidate_folder(t.dir, "other"), std::runtime_error);
}

TEST(CandidateImport, ResizesToTheViewResolution) {
  TempScene t;
  t.write("v1", "000_0001", 0, 4, 2);  // constant images: bilinear resize keeps the bytes
  auto c = import_candidates(t.dir, "v1", {{"000_0001", 8, 4}}, 1);
  EXPECT_EQ(c->views[0].width, 8);
  EXPECT_EQ(c->views[0].data.size(), 8u * 4 * 5);
  EXPECT_EQ(c->pixel(0, 0, 7, 3)[1], 10);
  EXPECT_EQ(c->pixel(0, 0, 0, 0)[3], 100);
}

TEST(CandidateImport, ClearErrors) {
  TempScene t;
  try {
    import_candidates(t.dir, "auto", {{"000_0001", 4, 4}}, 1);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("1_single_view_prediction"), std::string::npos) << e.what();
  }
  for (int k = 0; k < 2; ++k) t.write("v", "000_0001", k, 4, 4);
  try {
    import_candidates(t.dir, "v", {{"000_0001", 4, 4}}, 3);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("fewer than K = 3"), std::string::npos) << e.what();
  }
  EXPECT_THROW(import_candidates(t.dir, "other", {{"000_0001", 4, 4}}, 1), std::runtime_error);
  EXPECT_THROW(import_candidates(t.dir, "v", {{"005_0001", 4, 4}}, 1), std::runtime_error);
}

TEST(CandidateImport, FingerprintFollowsTheFiles) {
  TempScene t;
  t.write("v", "000_0001", 0, 4, 4);
  const Hash128 a = candidate_fingerprint(t.dir, "v");
  EXPECT_EQ(a, candidate_fingerprint(t.dir, "v"));
  t.write("v", "000_0001", 1, 4, 4);
  EXPECT_NE(a, candidate_fingerprint(t.dir, "v"));
}

}  // namespace
}  // namespace iif
