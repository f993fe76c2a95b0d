// Layout recognition: each layout by its camera file, none and several as errors naming what
// was (not) found, and load_scene running the layout's own loader.
#include "scene/scene_layout.h"

#include <gtest/gtest.h>

#include <fstream>

#include "scene/colmap_fixture.h"
#include "scene/fipt_fixture.h"
#include "scene/load_test_util.h"

namespace fs = std::filesystem;
using namespace iif;
using namespace iif::scene;
using iif::scene::testing::ColmapFixture;
using iif::scene::testing::FiptFixture;

namespace {

using iif::scene::testing::error_of;

std::string detect_error(const fs::path& root, const LoadOptions& opt = {}) {
  return error_of([&] { detect_layout(root, opt); });
}

}  // namespace

TEST(SceneLayout, NamesRoundTrip) {
  for (SceneLayout l : {SceneLayout::Fipt, SceneLayout::Nerfstudio, SceneLayout::Colmap})
    EXPECT_EQ(layout_from_name(layout_name(l)), l);
  EXPECT_FALSE(layout_from_name("auto").has_value());
}

TEST(SceneLayout, RecognisesFiptAndColmapAndLoadsThem) {
  FiptFixture fipt("layout");
  fipt.write_all();
  EXPECT_EQ(detect_layout(fipt.root, {}), SceneLayout::Fipt);
  LoadReport rep;
  EXPECT_EQ(load_scene(fipt.root, SceneLayout::Fipt, {}, rep)->views.size(), 3u);

  ColmapFixture col("layout");
  col.write_all();
  EXPECT_EQ(detect_layout(col.root, {}), SceneLayout::Colmap);
  EXPECT_EQ(load_scene(col.root, SceneLayout::Colmap, {}, rep)->views[0].name, "view_0");
  // The model directly under sparse/, in binary, with the sparse parameter pointing elsewhere.
  fs::remove_all(col.root / "sparse");
  col.write_model(true, col.root / "sparse");
  EXPECT_EQ(detect_layout(col.root, {}), SceneLayout::Colmap);
  LoadOptions other;
  other.sparse = "model";
  EXPECT_HAS(detect_error(col.root, other), "no scene layout recognised");
  fs::rename(col.root / "sparse", col.root / "model");
  EXPECT_EQ(detect_layout(col.root, other), SceneLayout::Colmap);
  EXPECT_FALSE(scene_input_files(col.root, SceneLayout::Colmap, other).empty());
}

TEST(SceneLayout, RecognisesNerfstudioByItsTransforms) {
  ColmapFixture dir("ns");  // only its folder: the files below are nerfstudio's
  std::ofstream(dir.root / "transforms.json") << "{}";
  EXPECT_EQ(detect_layout(dir.root, {}), SceneLayout::Nerfstudio);
  fs::create_directories(dir.root / "dslr" / "nerfstudio");
  fs::rename(dir.root / "transforms.json", dir.root / "dslr" / "nerfstudio" / "transforms.json");
  EXPECT_EQ(detect_layout(dir.root, {}), SceneLayout::Nerfstudio);
}

TEST(SceneLayout, NoneOrSeveralIsAnErrorNamingWhatWasFound) {
  ColmapFixture dir("none");
  EXPECT_HAS(detect_error(dir.root), "no scene layout recognised");
  EXPECT_HAS(detect_error(dir.root), "sparse/0/ or sparse/ with cameras.bin|txt (COLMAP)");
  EXPECT_HAS(detect_error(dir.root / "missing"), "scene folder not found");
  // A FIPT scene that someone also ran COLMAP on.
  dir.write_model();
  fs::create_directories(dir.root / "train");
  std::ofstream(dir.root / "train" / "transforms.json") << "{}";
  std::string e = detect_error(dir.root);
  EXPECT_HAS(e, "several layouts: fipt (");
  EXPECT_HAS(e, "colmap (" + (dir.sparse() / "cameras.txt").string() + ")");
  EXPECT_HAS(e, "--set scene.layout=NAME");
}
