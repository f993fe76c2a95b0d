// scene/exif_exposure.h: relative exposures from ExposureTime x ISO / FNumber^2 over the median,
// the fields that only some files have, and a JPEG's EXIF read back through OpenImageIO.
#include "scene/exif_exposure.h"

#include <gtest/gtest.h>
#include <OpenImageIO/imageio.h>
#include <unistd.h>

#include <filesystem>
#include <vector>

namespace iif::scene {
namespace {
namespace fs = std::filesystem;

TEST(ExifExposure, ExposureTimeTimesIsoOverApertureAreaRelativeToTheMedian) {
  // 1/100 s at f/4 ISO 100 is the median; 1/25 s is 2 stops over, f/8 2 stops under, ISO 800 3 over.
  const std::vector<ExifExposure> e = {{0.01, 4, 100}, {0.04, 4, 100}, {0.01, 8, 100}, {0.01, 4, 800}, {0.01, 4, 100}};
  std::string why, note;
  const auto rel = relative_exposures(e, {}, &why, &note);
  ASSERT_TRUE(rel) << why;
  const std::vector<float> want = {1, 4, 0.25f, 8, 1};
  ASSERT_EQ(rel->size(), want.size());
  for (size_t i = 0; i < want.size(); ++i) EXPECT_FLOAT_EQ((*rel)[i], want[i]) << i;
  EXPECT_TRUE(note.empty()) << note;
}

TEST(ExifExposure, AFieldSomeFilesLackIsTakenAsConstantAndAMissingTimeIsNoAnswer) {
  std::string why, note;
  // ISO missing in one file: left out everywhere; FNumber still counts.
  auto rel = relative_exposures({{0.01, 4, 0}, {0.01, 2, 400}, {0.02, 4, 400}}, {}, &why, &note);
  ASSERT_TRUE(rel) << why;
  EXPECT_FLOAT_EQ((*rel)[0], 0.5f);  // median: 0.02 / 16 (the third)
  EXPECT_FLOAT_EQ((*rel)[1], 2.0f);
  EXPECT_FLOAT_EQ((*rel)[2], 1.0f);
  EXPECT_NE(note.find("ISO"), std::string::npos) << note;
  EXPECT_EQ(note.find("FNumber"), std::string::npos) << note;
  // No ExposureTime in one file: no exposures at all, and the file is named.
  EXPECT_FALSE(relative_exposures({{0.01, 4, 100}, {0, 4, 100}}, {"a.jpg", "b.jpg"}, &why, &note));
  EXPECT_NE(why.find("b.jpg"), std::string::npos) << why;
  EXPECT_TRUE(relative_exposures({}, {}, &why, &note)->empty());
}

TEST(ExifExposure, ReadsAJpegsFieldsAndNothingFromAFileWithout) {
  const fs::path dir = fs::temp_directory_path() / ("iif_exif_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  OIIO::ImageSpec spec(4, 2, 3, OIIO::TypeDesc::UINT8);
  spec.attribute("ExposureTime", 0.008f);
  spec.attribute("FNumber", 5.6f);
  spec.attribute("Exif:PhotographicSensitivity", 200);
  const std::vector<unsigned char> pixels(4 * 2 * 3, 128);
  const fs::path jpg = dir / "a.jpg";
  auto out = OIIO::ImageOutput::create(jpg.string());
  ASSERT_TRUE(out && out->open(jpg.string(), spec) && out->write_image(OIIO::TypeDesc::UINT8, pixels.data()));
  out->close();
  const ExifExposure e = read_exif_exposure(jpg);
  EXPECT_NEAR(e.seconds, 0.008, 1e-6);
  EXPECT_NEAR(e.f_number, 5.6, 1e-6);
  EXPECT_NEAR(e.iso, 200, 1e-9);
  const ExifExposure none = read_exif_exposure(dir / "missing.jpg");
  EXPECT_EQ(none.seconds, 0);
  EXPECT_EQ(none.iso, 0);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace iif::scene
