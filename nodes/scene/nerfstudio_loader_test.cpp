// nerfstudio / ScanNet++ loader: a transforms.json + PLY + images folder is written by the
// test, loaded and checked (intrinsics, per-frame overrides, OpenGL -> OpenCV poses, PLY face
// ids, segmentation maps), and each bad input must fail with the file named.
#include "scene/nerfstudio_loader.h"

#include <unistd.h>

#include <gtest/gtest.h>
#include <OpenImageIO/imageio.h>

#include <cmath>
#include <fstream>

#include "core/image_io.h"
#include "io/ply.h"
#include "scene/load_test_util.h"

namespace fs = std::filesystem;
using namespace iif;
using namespace iif::scene;
using nlohmann::json;

namespace {

using iif::scene::testing::error_of;

struct NsFixture {
  fs::path root;
  json tf;
  explicit NsFixture(const std::string& tag) {
    root = fs::temp_directory_path() / ("iif_ns_" + tag + "_" + std::to_string(::getpid()));
    fs::remove_all(root);
    fs::create_directories(root / "images");
    tf = {{"camera_model", "OPENCV"}, {"fl_x", 20.0}, {"fl_y", 22.0}, {"cx", 7.5}, {"cy", 5.0}, {"w", 16}, {"h", 10},
          {"k1", 0.0}, {"frames", json::array()}};
    for (int i = 0; i < 3; ++i) add_frame("images/frame_" + std::to_string(i) + ".png", gl_pose(float(i)));
  }
  ~NsFixture() { fs::remove_all(root); }
  // OpenGL camera at (x, 0, 4) looking down -z (identity rotation).
  static json gl_pose(float x) { return {{1, 0, 0, x}, {0, 1, 0, 0}, {0, 0, 1, 4}, {0, 0, 0, 1}}; }
  void add_frame(const std::string& path, const json& pose) {
    tf["frames"].push_back({{"file_path", path}, {"transform_matrix", pose}});
  }
  void write(bool images = true) {
    std::ofstream(root / "transforms.json") << tf.dump(2);
    if (images)
      for (const auto& fr : tf["frames"]) {
        int w = fr.value("w", tf["w"].get<int>()), h = fr.value("h", tf["h"].get<int>());
        write_image(root / fr["file_path"].get<std::string>(), Image(w, h, 3, 0.5f));
      }
  }
  void write_mesh(ply::Format f = ply::Format::BinaryLittleEndian, bool with_ids = true) {
    std::vector<std::array<float, 3>> pos{{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}};
    std::vector<std::array<uint32_t, 3>> tri{{0, 1, 2}, {0, 2, 3}};
    std::map<std::string, std::vector<int32_t>> props;
    if (with_ids) props["object_id"] = {0, 2};
    ply::write(root / "scans" / "scene.ply", f, pos, tri, props);
  }
};

std::string load_error(const fs::path& root, const LoadOptions& opt = {}) {
  return error_of([&] {
    LoadReport rep;
    load_nerfstudio(root, opt, rep);
  });
}

}  // namespace

TEST(NerfstudioLoader, LoadsIntrinsicsPosesAndPlyObjectIds) {
  NsFixture fx("basic");
  fx.tf["frames"][1]["fl_x"] = 30.0;  // per-frame override
  fx.tf["frames"][1]["w"] = 12;
  fx.write();
  fx.write_mesh();
  LoadReport rep;
  auto s = load_nerfstudio(fx.root, {}, rep);
  ASSERT_EQ(s->views.size(), 3u);
  EXPECT_TRUE(s->ldr);
  EXPECT_EQ(s->views[0].name, "frame_0");
  const Camera& c0 = s->views[0].camera;
  EXPECT_EQ(c0.fx, 20.0f);
  EXPECT_EQ(c0.fy, 22.0f);
  EXPECT_EQ(c0.cx, 7.5f);
  EXPECT_EQ(c0.cy, 5.0f);
  EXPECT_EQ(c0.width, 16);
  EXPECT_EQ(s->views[1].camera.fx, 30.0f);
  EXPECT_EQ(s->views[1].camera.width, 12);
  // Objects: ids 0 and 2 -> three objects (1 unused), triangle 1 is object 2.
  EXPECT_EQ(s->mesh.num_objects(), 3u);
  EXPECT_EQ(s->mesh.object_id, (std::vector<int32_t>{0, 2}));
  EXPECT_TRUE(s->views[0].object_index.empty());
  // OpenGL camera at (0, 0, 4) looking down -z: the world origin is in front, at the principal
  // point; a point up (+y world) appears above the centre (smaller v), right (+x) to the right.
  Vec2f uv;
  ASSERT_TRUE(c0.project({0, 0, 0}, uv));
  EXPECT_NEAR(uv.x, 7.5f, 1e-5f);
  EXPECT_NEAR(uv.y, 5.0f, 1e-5f);
  ASSERT_TRUE(c0.project({0.4f, 0.8f, 0}, uv));
  EXPECT_NEAR(uv.x, 7.5f + 20.0f * 0.4f / 4.0f, 1e-4f);
  EXPECT_NEAR(uv.y, 5.0f - 22.0f * 0.8f / 4.0f, 1e-4f);
  // Same in the nerfstudio convention: ray dir (u - cx)/fx, -(v - cy)/fy, -1 rotated by c2w_gl.
  Ray r = c0.ray(3.0f, 8.0f);
  Vec3f expect = normalize(Vec3f{(3.0f - 7.5f) / 20.0f, -(8.0f - 5.0f) / 22.0f, -1.0f});
  EXPECT_NEAR(dot(r.dir, expect), 1.0f, 1e-6f);
  // One warning: LDR without exposure.
  ASSERT_EQ(rep.warnings.size(), 1u);
  EXPECT_HAS(rep.warnings[0], "exposure");
}

// Frames without 'exposure' whose JPEGs carry EXIF: the exposures come from it (relative to the
// median); once one frame records an exposure, the others get 1, with a warning counting them.
TEST(NerfstudioLoader, FramesWithoutExposureTakeTheirJpegsExif) {
  NsFixture fx("exif");
  fx.tf["frames"] = json::array();
  const float seconds[3] = {1 / 50.0f, 1 / 200.0f, 1 / 100.0f};
  for (int i = 0; i < 3; ++i) {
    const std::string path = "images/frame_" + std::to_string(i) + ".jpg";
    fx.add_frame(path, NsFixture::gl_pose(float(i)));
    OIIO::ImageSpec spec(16, 10, 3, OIIO::TypeDesc::UINT8);
    spec.attribute("ExposureTime", seconds[i]);
    const std::vector<unsigned char> pixels(16 * 10 * 3, 90);
    auto out = OIIO::ImageOutput::create((fx.root / path).string());
    ASSERT_TRUE(out && out->open((fx.root / path).string(), spec) &&
                out->write_image(OIIO::TypeDesc::UINT8, pixels.data()));
    out->close();
  }
  fx.write(/*images=*/false);
  fx.write_mesh();
  LoadReport rep;
  auto s = load_nerfstudio(fx.root, {}, rep);
  ASSERT_EQ(s->views.size(), 3u);
  const float want[3] = {2.0f, 0.5f, 1.0f};  // over the median 1/100 s (EXIF rationals: relative tolerance)
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(s->views[i].exposure, want[i], 1e-3f * want[i]) << i;
  EXPECT_TRUE(rep.warnings.empty()) << rep.warnings[0];

  fx.tf["frames"][1]["exposure"] = 0.7;
  fx.write(/*images=*/false);
  LoadReport mixed;
  auto m = load_nerfstudio(fx.root, {}, mixed);
  EXPECT_FLOAT_EQ(m->views[0].exposure, 1.0f);
  EXPECT_FLOAT_EQ(m->views[1].exposure, 0.7f);
  ASSERT_EQ(mixed.warnings.size(), 1u);
  EXPECT_HAS(mixed.warnings[0], "2 of 3 frames record no 'exposure'");
}

TEST(NerfstudioLoader, AsciiPlyWithoutIdsIsOneObjectAndSegmentationMapsAreUsed) {
  NsFixture fx("seg");
  fx.write();
  fx.write_mesh(ply::Format::Ascii, false);
  for (int i = 0; i < 3; ++i) {
    ImageU8 seg(16, 10, 1, 1);  // value 1 = object 0 with index_offset 1
    seg.at(0, 0) = 0;           // background
    write_image_u8(fx.root / "seg" / ("frame_" + std::to_string(i) + ".png"), seg);
  }
  LoadOptions opt;
  opt.segmentation = "seg";
  opt.index_offset = 1;
  LoadReport rep;
  auto s = load_nerfstudio(fx.root, opt, rep);
  EXPECT_EQ(s->mesh.object_names, (std::vector<std::string>{"scene"}));
  ASSERT_EQ(s->views[2].object_index.size(), 160u);
  EXPECT_EQ(s->views[2].object_index[0], -1);
  EXPECT_EQ(s->views[2].object_index[1], 0);
  // A map id of 2 -> object 1 of a one-object mesh: out of range.
  ImageU8 seg(16, 10, 1, 2);
  write_image_u8(fx.root / "seg" / "frame_1.png", seg);
  auto msg = load_error(fx.root, opt);
  EXPECT_HAS(msg, "seg/frame_1.png: object id out of range");
  // Resolution mismatch between the segmentation folder and the images.
  write_image_u8(fx.root / "seg" / "frame_1.png", ImageU8(8, 10, 1, 1));
  msg = load_error(fx.root, opt);
  EXPECT_HAS(msg, "seg/frame_1.png: resolution mismatch: 8x10");
  fs::remove(fx.root / "seg" / "frame_1.png");
  msg = load_error(fx.root, opt);
  EXPECT_HAS(msg, "seg/frame_1.png: file not found");
}

TEST(NerfstudioLoader, SkipsBadFramesMaxViewsScaleDownAndImagesDir) {
  NsFixture fx("opts");
  fx.tf["frames"][0]["is_bad"] = true;
  fx.write();
  fx.write_mesh();
  LoadOptions opt;
  opt.max_views = 1;
  opt.scale_down = 2;
  LoadReport rep;
  auto s = load_nerfstudio(fx.root, opt, rep);
  ASSERT_EQ(s->views.size(), 1u);
  EXPECT_EQ(s->views[0].name, "frame_1");
  EXPECT_EQ(s->views[0].camera.width, 8);
  EXPECT_EQ(s->views[0].camera.fx, 10.0f);
  EXPECT_EQ(s->views[0].camera.cx, 3.75f);
  // ScanNet++ style: transforms.json in dslr/nerfstudio/, file_path relative to images_dir.
  fs::create_directories(fx.root / "dslr" / "nerfstudio");
  fs::rename(fx.root / "transforms.json", fx.root / "dslr" / "nerfstudio" / "transforms.json");
  LoadOptions sp;
  sp.images_dir = ".";
  LoadReport rep2;
  auto s2 = load_nerfstudio(fx.root, sp, rep2);
  EXPECT_EQ(s2->views.size(), 2u);
  LoadOptions wrong;  // without images_dir the paths resolve under dslr/nerfstudio/
  EXPECT_HAS(load_error(fx.root, wrong), "dslr/nerfstudio/images/frame_1.png: file not found");
}

TEST(NerfstudioLoaderErrors, NamedFilesAndProblems) {
  NsFixture fx("err");
  fx.write();
  EXPECT_HAS(load_error(fx.root), "scans/scene.ply: file not found");
  fx.write_mesh();
  // Missing intrinsics.
  json saved = fx.tf;
  fx.tf.erase("fl_y");
  fx.write(false);
  EXPECT_HAS(load_error(fx.root), "transforms.json: frame 0: missing 'fl_y'");
  // Image size disagrees with w, h.
  fx.tf = saved;
  fx.write();
  write_image(fx.root / "images" / "frame_2.png", Image(15, 10, 3));
  EXPECT_HAS(load_error(fx.root), "images/frame_2.png: resolution mismatch: 15x10, but");
  fx.write();
  // Singular pose.
  fx.tf["frames"][1]["transform_matrix"] = json{{1, 0, 0, 0}, {0, 0, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};
  fx.write(false);
  EXPECT_HAS(load_error(fx.root), "transforms.json: frame 1: pose rotation is singular");
  // Missing image.
  fx.tf = saved;
  fx.write();
  fs::remove(fx.root / "images" / "frame_0.png");
  EXPECT_HAS(load_error(fx.root), "images/frame_0.png: file not found");
  fx.write();
  // Fisheye camera models are refused.
  fx.tf["camera_model"] = "OPENCV_FISHEYE";
  fx.write(false);
  EXPECT_HAS(load_error(fx.root), "camera_model 'OPENCV_FISHEYE' is not a pinhole model");
  fx.tf = saved;
  fx.write(false);
  // A PLY face property asked for by name but absent.
  LoadOptions opt;
  opt.face_property = "label";
  EXPECT_HAS(load_error(fx.root, opt), "scene.ply: face property 'label' not found (face properties: object_id)");
  // Distortion coefficients warn.
  fx.tf["k1"] = 0.1;
  fx.write(false);
  LoadReport rep;
  load_nerfstudio(fx.root, {}, rep);
  bool warned = false;
  for (auto& w : rep.warnings) warned |= w.find("distortion") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST(NerfstudioLoader, InputFilesCoverWhatTheLoaderReads) {
  NsFixture fx("files");
  fx.write();
  fx.write_mesh();
  LoadReport rep;
  load_nerfstudio(fx.root, {}, rep);
  auto listed = nerfstudio_input_files(fx.root, {});
  for (const auto& f : rep.files)
    EXPECT_NE(std::find(listed.begin(), listed.end(), f), listed.end()) << f << " read but not fingerprinted";
}
