// COLMAP folder loader: the test writes a sparse model, images and a mesh, loads them and
// checks the camera convention against hand-projected points, text vs binary, undistortion,
// objects from labels or components, ground truth by image name, and each bad input's error.
#include "scene/colmap_loader.h"

#include <gtest/gtest.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>

#include "scene/brackets.h"
#include "scene/colmap_camera.h"
#include "scene/colmap_export.h"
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

std::string load_error(const fs::path& root, const LoadOptions& opt = {}) {
  return error_of([&] {
    LoadReport rep;
    load_colmap(root, opt, rep);
  });
}

bool has_warning(const LoadReport& r, const std::string& part) {
  for (const auto& w : r.warnings)
    if (w.find(part) != std::string::npos) return true;
  return false;
}

// Unit quaternion of a rotation by `angle` about `axis`.
std::array<double, 4> axis_angle(double angle, double x, double y, double z) {
  double n = std::sqrt(x * x + y * y + z * z), s = std::sin(angle / 2) / n;
  return {std::cos(angle / 2), x * s, y * s, z * s};
}

}  // namespace

TEST(ColmapLoader, LoadsViewsByNameWithIntrinsicsAndLabelledObjects) {
  ColmapFixture fx("basic");
  fx.write_all();
  LoadReport rep;
  auto s = load_colmap(fx.root, {}, rep);
  ASSERT_EQ(s->views.size(), 3u);
  // Sorted by image name, not by image id.
  EXPECT_EQ(s->views[0].name, "view_0");
  EXPECT_EQ(s->views[2].name, "view_2");
  const Camera& c = s->views[0].camera;
  EXPECT_EQ(c.width, 16);
  EXPECT_EQ(c.height, 10);
  EXPECT_FLOAT_EQ(c.fx, 20.0f);
  EXPECT_FLOAT_EQ(c.fy, 22.0f);
  EXPECT_FLOAT_EQ(c.cx, 7.5f);
  EXPECT_FLOAT_EQ(c.cy, 5.0f);
  // view_0 is image id 12 with camera centre (1, 0, -4).
  EXPECT_NEAR(c.c2w.translation().x, 1.0f, 1e-6f);
  EXPECT_NEAR(c.c2w.translation().z, -4.0f, 1e-6f);
  EXPECT_TRUE(s->ldr);
  EXPECT_FLOAT_EQ(s->views[1].exposure, 1.0f);
  EXPECT_TRUE(s->views[0].object_index.empty());  // later stages ray-cast the ids
  EXPECT_FALSE(s->has_truth());
  // PLY label values 3 and 1 are objects 3 and 1 (names object_<k>), as nerfstudio's PLY.
  EXPECT_EQ(s->mesh.num_objects(), 4u);
  EXPECT_EQ(s->mesh.object_id, (std::vector<int32_t>{3, 3, 1, 1}));
  // PNG files without EXIF: no exposures to read, so every view gets 1, with a warning.
  EXPECT_TRUE(has_warning(rep, "has no EXIF ExposureTime, so every LDR view gets exposure 1"));
}

// Photos as a camera writes them: JPEG with EXIF. An exposure-bracketed pose (view_0 at 1/400 s
// against 1/100 s) reads 2 stops under, and ISO and aperture count; `exposures: unit`
// (exif_exposures false) gives 1 everywhere.
TEST(ColmapLoader, LdrExposuresComeFromTheImagesExif) {
  ColmapFixture fx("exif");
  fx.write_model();
  fx.write_ply(true);
  const struct {
    float seconds, f_number;
    int iso;
  } settings[3] = {{1 / 400.0f, 4, 100}, {1 / 100.0f, 4, 100}, {1 / 100.0f, 2.8f, 400}};  // view_0, _1, _2
  for (const auto& im : fx.model.images) {
    const ColmapCamera* c = fx.model.camera(im.camera_id);
    const int v = im.name[5] - '0';
    OIIO::ImageSpec spec(int(c->width), int(c->height), 3, OIIO::TypeDesc::UINT8);
    spec.attribute("ExposureTime", settings[v].seconds);
    spec.attribute("FNumber", settings[v].f_number);
    spec.attribute("Exif:PhotographicSensitivity", settings[v].iso);
    const std::vector<unsigned char> pixels(size_t(c->width) * c->height * 3, 100);
    fs::path p = fx.root / "images" / im.name;
    p.replace_extension(".jpg");
    auto out = OIIO::ImageOutput::create(p.string());
    ASSERT_TRUE(out && out->open(p.string(), spec) && out->write_image(OIIO::TypeDesc::UINT8, pixels.data()));
    out->close();
  }
  LoadReport rep;
  auto s = load_colmap(fx.root, {}, rep);
  ASSERT_EQ(s->views.size(), 3u);
  EXPECT_TRUE(s->ldr);
  // H = t ISO / N^2: view_1's 1/100 s at f/4 ISO 100 is the median. EXIF stores the time as a
  // rational (1/100 reads back as 0.009999), hence the relative tolerance.
  const float want[3] = {0.25f, 1.0f, 4.0f * (16.0f / (2.8f * 2.8f))};
  for (int v = 0; v < 3; ++v) EXPECT_NEAR(s->views[v].exposure, want[v], 1e-3f * want[v]) << v;
  EXPECT_FALSE(has_warning(rep, "exposure 1"));
  ASSERT_FALSE(rep.notes.empty());
  EXPECT_NE(rep.notes[0].find("EXIF"), std::string::npos) << rep.notes[0];

  LoadOptions unit;
  unit.exif_exposures = false;
  LoadReport rep2;
  auto u = load_colmap(fx.root, unit, rep2);
  for (const auto& v : u->views) EXPECT_FLOAT_EQ(v.exposure, 1.0f);
}

TEST(ColmapLoader, CameraProjectsKnownPointsAsColmapsConventionSays) {
  ColmapFixture fx("proj");
  fx.model.cameras[0] = {1, ColmapModelId::Pinhole, 64, 48, {50.0, 55.0, 31.0, 25.5}};
  fx.model.images.resize(2);
  fx.model.images[0].qvec = axis_angle(0.4, 0.3, -1.0, 0.2);
  fx.model.images[0].tvec = {0.2, -0.1, 3.0};
  fx.model.images[1].qvec = axis_angle(2.6, -0.5, 0.4, 0.9);
  fx.model.images[1].tvec = {-0.3, 0.4, 2.5};
  fx.write_model(true);
  fx.write_images();
  fx.write_ply(true);
  // The mesh check needs the cameras near the mesh; these are within a few units.
  LoadReport rep;
  auto s = load_colmap(fx.root, {}, rep);
  ASSERT_EQ(s->views.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    // Views are in name order: view_1 is images[1], view_2 is images[0].
    const ColmapImage& im = fx.model.images[1 - i];
    const Camera& cam = s->views[i].camera;
    ASSERT_EQ(s->views[i].name, fs::path(im.name).stem().string());
    // COLMAP: X_cam = R(q) X + t; pixel = (fx X_cam.x / X_cam.z + cx, fy X_cam.y / X_cam.z + cy),
    // computed here with R(q) written out from the quaternion (Hamilton, as Eigen and COLMAP).
    const double w = im.qvec[0], x = im.qvec[1], y = im.qvec[2], z = im.qvec[3];
    const double R[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                            {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                            {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
    for (Vec3f q : {Vec3f{0.1f, -0.2f, 3.0f}, Vec3f{-0.5f, 0.4f, 1.5f}, Vec3f{0.0f, 0.0f, 2.0f}}) {
      // World point P with camera coordinates q: P = Rᵀ (q - t).
      double d[3] = {q.x - im.tvec[0], q.y - im.tvec[1], q.z - im.tvec[2]};
      Vec3f P{float(R[0][0] * d[0] + R[1][0] * d[1] + R[2][0] * d[2]),
              float(R[0][1] * d[0] + R[1][1] * d[1] + R[2][1] * d[2]),
              float(R[0][2] * d[0] + R[1][2] * d[1] + R[2][2] * d[2])};
      float u = 50.0f * q.x / q.z + 31.0f, v = 55.0f * q.y / q.z + 25.5f;
      Vec2f uv;
      ASSERT_TRUE(cam.project(P, uv));
      EXPECT_NEAR(uv.x, u, 2e-3f);
      EXPECT_NEAR(uv.y, v, 2e-3f);
      Ray r = cam.ray(u, v);
      Vec3f to = P - r.origin;
      EXPECT_NEAR(length(cross(to, r.dir)) / length(to), 0.0f, 1e-5f);
      EXPECT_GT(dot(to, r.dir), 0.0f);
    }
  }
}

TEST(ColmapLoader, TextAndBinaryModelsLoadIdentically) {
  ColmapFixture fx("txtbin");
  fx.model.images[1].qvec = axis_angle(0.3, 1, 2, 3);
  fx.write_all();
  LoadReport rep;
  auto from_text = load_colmap(fx.root, {}, rep);
  fs::remove_all(fx.sparse());
  fx.write_model(true, fx.root / "sparse");  // and under sparse/ instead of sparse/0/
  auto from_bin = load_colmap(fx.root, {}, rep);
  EXPECT_EQ(from_text->content_hash(), from_bin->content_hash());
  EXPECT_EQ(from_bin->views[1].camera.c2w.m, from_text->views[1].camera.c2w.m);
}

TEST(ColmapLoader, HdrImageOfTheSameStemStandsInAndTruthIsReadByName) {
  ColmapFixture fx("hdr");
  fx.write_model();
  fx.write_images(".exr");  // the model names .png; the folder holds HDR merges
  fx.write_ply(true);
  for (const char* d : {"BaseCol", "Roughness", "Metallic", "Emit", "IndexMA"}) {
    fs::create_directories(fx.root / "ground_truth" / d);
    for (int i = 0; i < 3; ++i) {
      float v = std::string(d) == "IndexMA" ? (i == 1 ? 3.0f : -1.0f) : 0.1f * float(i + 1);
      write_image(fx.root / "ground_truth" / d / ("view_" + std::to_string(i) + ".exr"), Image(16, 10, 3, v));
    }
  }
  LoadReport rep;
  auto s = load_colmap(fx.root, {}, rep);
  EXPECT_FALSE(s->ldr);
  ASSERT_TRUE(s->has_truth());
  EXPECT_NEAR(s->views[2].truth.albedo.at(0, 0, 1), 0.3f, 1e-3f);  // EXR files are half floats
  EXPECT_EQ(s->views[1].truth.roughness.channels, 1);
  EXPECT_EQ(s->views[1].object_index[5], 3);
  EXPECT_EQ(s->views[0].object_index[5], -1);
  LoadOptions no_truth;
  no_truth.load_truth = false;
  EXPECT_FALSE(load_colmap(fx.root, no_truth, rep)->has_truth());
  // A truth folder that lacks a view's file is an error naming it.
  fs::remove(fx.root / "ground_truth" / "Metallic" / "view_1.exr");
  EXPECT_HAS(load_error(fx.root), "ground_truth/Metallic/view_1.exr: file not found");
}

TEST(ColmapLoader, UnlabelledMeshGivesObjectsFromConnectedComponents) {
  ColmapFixture fx("components");
  fx.write_model();
  fx.write_images();
  fx.write_ply(false, "scene.ply");
  LoadReport rep;
  auto s = load_colmap(fx.root, {}, rep);
  EXPECT_EQ(s->mesh.num_objects(), 1u + 1u);  // the first quad, then the second as "small_components"
  EXPECT_EQ(s->mesh.object_id, (std::vector<int32_t>{0, 0, 1, 1}));
  EXPECT_TRUE(has_warning(rep, "objects are its 2 connected components"));
  LoadOptions single;
  single.components_when_unlabeled = false;
  auto one = load_colmap(fx.root, single, rep);
  EXPECT_EQ(one->mesh.num_objects(), 1u);
  // An OBJ with groups keeps them.
  std::ofstream(fx.root / "scene.obj") << "v -2 -1 0\nv 2 -1 0\nv 2 1 0\nv -2 1 0\no floor\nf 1 2 3\no wall\nf 1 3 4\n";
  auto obj = load_colmap(fx.root, {}, rep);  // scene.obj comes before scene.ply
  EXPECT_EQ(obj->mesh.object_names, (std::vector<std::string>{"floor", "wall"}));
}

TEST(ColmapLoader, DistortedModelsAreUndistortedIntoThePinhole) {
  ColmapFixture fx("undistort");
  const int W = 40, H = 30;
  const double f = 30, cx = 20, cy = 15, k1 = -0.2, k2 = 0.05, p1 = 0.01, p2 = -0.005;
  fx.model.cameras[0] = {1, ColmapModelId::OpenCV, uint64_t(W), uint64_t(H), {f, f * 1.1, cx, cy, k1, k2, p1, p2}};
  fx.write_model();
  // The distorted photo is a ramp in its own x: value at pixel centre (x + 0.5) is x + 0.5.
  for (const auto& im : fx.model.images) {
    Image ramp(W, H, 3);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x)
        for (int c = 0; c < 3; ++c) ramp.at(x, y, c) = float(x) + 0.5f;
    const std::string stem = fs::path(im.name).stem().string();
    write_image(fx.root / "images" / (stem + ".exr"), ramp);
    // Truth and ids on the photo's pixel grid: the same ramp, and object 3 left of x = 20, 1 right.
    write_image(fx.root / "ground_truth" / "BaseCol" / (stem + ".exr"), ramp);
    Image ids(W, H, 1);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) ids.at(x, y) = x < 20 ? 3.0f : 1.0f;
    write_image(fx.root / "ground_truth" / "IndexMA" / (stem + ".exr"), ids);
  }
  fx.write_ply(true);
  LoadReport rep;
  auto s = load_colmap(fx.root, {}, rep);
  const View& v = s->views[0];
  // The truth is resampled with the photo; the ids with the nearest source pixel.
  EXPECT_EQ(v.truth.albedo.data, v.image.data);
  EXPECT_FLOAT_EQ(v.camera.fx, float(f));
  EXPECT_FLOAT_EQ(v.camera.fy, float(f * 1.1));
  // Undistorted pixel (x, y) shows the photo at the OpenCV-distorted position of its ray:
  // bilinear sampling of a ramp is exact, so the value is that position's x.
  double max_shift = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      double u = (x + 0.5 - cx) / f, w = (y + 0.5 - cy) / (f * 1.1), r2 = u * u + w * w;
      double ud = u * (1 + k1 * r2 + k2 * r2 * r2) + 2 * p1 * u * w + p2 * (r2 + 2 * u * u);
      double xd = f * ud + cx;
      if (xd < 0.5 || xd > W - 0.5) continue;  // clamped at the edge
      EXPECT_NEAR(v.image.at(x, y, 0), xd, 1e-3) << x << "," << y;
      if (std::abs(xd - 20.0) > 0.01) {
        EXPECT_EQ(v.object_index[size_t(y) * W + x], xd < 20.0 ? 3 : 1) << x << "," << y;
      }
      max_shift = std::max(max_shift, std::abs(xd - (x + 0.5)));
    }
  EXPECT_GT(max_shift, 2.0);  // the distortion is not negligible, so the test means something
  EXPECT_TRUE(has_warning(rep, "undistorted 3 images into pinhole cameras"));

  // RADIAL / SIMPLE_RADIAL use COLMAP's radial terms.
  ColmapCamera radial{1, ColmapModelId::Radial, 10, 10, {10, 5, 5, 0.1, 0.01}};
  Vec2f d = colmap_distort(radial, {0.5f, 0.0f});
  EXPECT_NEAR(d.x, 0.5 * (1 + 0.1 * 0.25 + 0.01 * 0.0625), 1e-6);
  ColmapCamera simple{1, ColmapModelId::SimpleRadial, 10, 10, {10, 5, 5, -0.3}};
  d = colmap_distort(simple, {0.0f, 0.4f});
  EXPECT_NEAR(d.y, 0.4 * (1 - 0.3 * 0.16), 1e-6);
}

TEST(ColmapLoaderErrors, NamedFilesAndEntries) {
  {
    ColmapFixture fx("unsupported");
    fx.model.cameras[0] = {1, ColmapModelId::OpenCVFisheye, 16, 10, {20, 20, 8, 5, 0.1, 0, 0, 0}};
    fx.write_all();
    EXPECT_HAS(load_error(fx.root), "cameras.txt: camera 1: camera model OPENCV_FISHEYE is not supported");
  }
  {
    ColmapFixture fx("missing_image");
    fx.write_all();
    fs::remove(fx.root / "images" / "view_1.png");
    EXPECT_HAS(load_error(fx.root), "images/view_1.png: file not found (named by image 11 'view_1.png' in");
  }
  {
    ColmapFixture fx("size");
    fx.write_all();
    write_image(fx.root / "images" / "view_2.png", Image(8, 10, 3, 0.5f));
    EXPECT_HAS(load_error(fx.root), "view_2.png: resolution mismatch: 8x10, but camera 1 of");
  }
  {
    ColmapFixture fx("far");
    fx.write_model();
    fx.write_images();
    std::vector<std::array<float, 3>> pos{{100, 100, 100}, {101, 100, 100}, {101, 101, 100}};
    ply::write(fx.root / "mesh.ply", ply::Format::BinaryLittleEndian, pos, {{0, 1, 2}}, {{"label", {0}}});
    EXPECT_HAS(load_error(fx.root), "mesh.ply: the mesh is far from the cameras");
  }
  {
    ColmapFixture fx("nomesh");
    fx.write_model();
    fx.write_images();
    EXPECT_HAS(load_error(fx.root), "scene.obj: file not found (nor mesh.ply, scene.ply");
  }
  {
    ColmapFixture fx("nomodel");
    fx.write_images();
    fx.write_ply(true);
    EXPECT_HAS(load_error(fx.root), "sparse/0: no COLMAP model (cameras.bin or cameras.txt)");
  }
  {
    ColmapFixture fx("dup");
    fx.model.images[1].name = "view_2.jpg";  // same stem as view_2.png
    fx.write_all();
    EXPECT_HAS(load_error(fx.root), "share the view name 'view_2'");
  }
  {
    ColmapFixture fx("mixed");
    fx.write_all();
    fs::remove(fx.root / "images" / "view_1.png");
    write_image(fx.root / "images" / "view_1.exr", Image(16, 10, 3, 0.5f));
    EXPECT_HAS(load_error(fx.root), "view_1.exr: mixes HDR and LDR input");
  }
}

TEST(ColmapLoader, UnregisteredImagesAndStrayPointsAreWarnings) {
  ColmapFixture fx("warn");
  fx.model.points = {{50, 50, 50}, {60, 60, 60}, {0, 0, 0}};
  fx.write_all();
  write_image(fx.root / "images" / "not_registered.png", Image(16, 10, 3, 0.5f));
  LoadReport rep;
  auto s = load_colmap(fx.root, {}, rep);
  EXPECT_EQ(s->views.size(), 3u);
  EXPECT_TRUE(has_warning(rep, "1 images are not in the COLMAP model (not registered) and are skipped, e.g. 'not_registered.png'"));
  EXPECT_TRUE(has_warning(rep, "only 1 of 3 sparse points lie within the mesh's bounding box"));
  // max_views and scale_down as the other loaders.
  LoadOptions o;
  o.max_views = 2;
  o.scale_down = 2;
  auto small = load_colmap(fx.root, o, rep);
  ASSERT_EQ(small->views.size(), 2u);
  EXPECT_EQ(small->views[0].camera.width, 8);
  EXPECT_FLOAT_EQ(small->views[0].camera.fx, 10.0f);
}

TEST(ColmapLoader, InputFilesCoverModelMeshImagesAndTruth) {
  ColmapFixture fx("files");
  fx.write_all();
  fs::create_directories(fx.root / "ground_truth" / "BaseCol");
  write_image(fx.root / "ground_truth" / "BaseCol" / "view_0.exr", Image(16, 10, 3, 0.5f));
  auto files = colmap_input_files(fx.root, {});
  auto has = [&](const fs::path& p) { return std::find(files.begin(), files.end(), p) != files.end(); };
  EXPECT_TRUE(has(fx.sparse() / "images.txt"));
  EXPECT_TRUE(has(fx.sparse() / "cameras.bin"));  // absent, hashed as missing: appearing changes the key
  EXPECT_TRUE(has(fx.root / "mesh.ply"));
  EXPECT_TRUE(has(fx.root / "images" / "view_1.png"));
  EXPECT_TRUE(has(fx.root / "ground_truth" / "BaseCol" / "view_0.exr"));
  EXPECT_NO_THROW(colmap_input_files(fx.root / "nonexistent", {}));
}

// A FIPT scene written as a COLMAP folder (colmap_export.h) loads as the same Scene: poses
// (through COLMAP's world-to-camera quaternions), intrinsics, images, truth, per-pixel ids and
// the mesh's objects. Both model encodings.
TEST(ColmapLoader, AFiptSceneExportedAsColmapLoadsAsTheSameScene) {
  FiptFixture fx("export");
  fx.write_all();
  LoadReport rep;
  auto fipt = load_fipt(fx.root, {}, rep);
  for (bool binary : {false, true}) {
    const fs::path out = fx.root.string() + (binary ? "_colmap_bin" : "_colmap_txt");
    ColmapExportOptions eo;
    eo.binary = binary;
    write_colmap_folder(*fipt, out, eo);
    EXPECT_TRUE(fs::exists(out / "sparse" / "0" / (binary ? "images.bin" : "images.txt")));
    auto col = load_colmap(out, {}, rep);
    fs::remove_all(out);
    ASSERT_EQ(col->views.size(), fipt->views.size());
    EXPECT_EQ(col->ldr, fipt->ldr);
    for (size_t i = 0; i < fipt->views.size(); ++i) {
      const View &a = fipt->views[i], &b = col->views[i];
      EXPECT_EQ(b.name, a.name);
      EXPECT_EQ(b.camera.width, a.camera.width);
      EXPECT_FLOAT_EQ(b.camera.fx, a.camera.fx);
      EXPECT_FLOAT_EQ(b.camera.cy, a.camera.cy);
      for (int k = 0; k < 16; ++k) EXPECT_NEAR(b.camera.c2w.m[k], a.camera.c2w.m[k], 1e-6f) << a.name << " entry " << k;
      EXPECT_EQ(b.image.data, a.image.data);
      EXPECT_EQ(b.object_index, a.object_index);
      EXPECT_EQ(b.truth.albedo.data, a.truth.albedo.data);
      EXPECT_EQ(b.truth.roughness.data, a.truth.roughness.data);
      EXPECT_EQ(b.truth.metallic.data, a.truth.metallic.data);
      EXPECT_EQ(b.truth.emission.data, a.truth.emission.data);
    }
    EXPECT_EQ(col->mesh.positions.size(), fipt->mesh.positions.size());
    EXPECT_EQ(col->mesh.triangles, fipt->mesh.triangles);
    EXPECT_EQ(col->mesh.object_id, fipt->mesh.object_id);
    EXPECT_EQ(col->mesh.object_names, fipt->mesh.object_names);
  }
}

// With exif_jpeg the LDR views are JPEG files carrying their exposures, as a camera's photos: a
// bracketed capture exported so loads with its exposures (relative to the median) and its
// brackets, the pixels within JPEG's rounding.
TEST(ColmapLoader, AnLdrSceneExportedAsJpegKeepsItsExposuresInExif) {
  FiptFixture fx("export_jpeg");
  fx.ldr = true;
  fx.write_all();
  LoadReport rep;
  auto fipt = load_fipt(fx.root, {}, rep);
  ASSERT_TRUE(fipt->ldr);
  ASSERT_GE(fipt->views.size(), 3u);
  const float exposures[3] = {1.0f, 1.0f / 16, 2.0f};  // view 1: a bracket 4 stops under
  for (size_t i = 0; i < fipt->views.size(); ++i) fipt->views[i].exposure = exposures[i % 3];
  const fs::path out = fx.root.string() + "_colmap_jpeg";
  ColmapExportOptions eo;
  eo.exif_jpeg = true;
  write_colmap_folder(*fipt, out, eo);
  EXPECT_TRUE(fs::exists(out / "images" / (fipt->views[0].name + ".jpg")));
  LoadReport rep2;
  auto col = load_colmap(out, {}, rep2);
  fs::remove_all(out);
  ASSERT_EQ(col->views.size(), fipt->views.size());
  std::vector<float> e;
  for (const View& v : fipt->views) e.push_back(v.exposure);
  std::nth_element(e.begin(), e.begin() + long(e.size() / 2), e.end());
  const float median = e[e.size() / 2];
  for (size_t i = 0; i < fipt->views.size(); ++i) {
    const float want = fipt->views[i].exposure / median;
    EXPECT_NEAR(col->views[i].exposure, want, 1e-3f * want) << i;
    float worst = 0;
    for (size_t k = 0; k < fipt->views[i].image.data.size(); ++k)
      worst = std::max(worst, std::abs(col->views[i].image.data[k] - fipt->views[i].image.data[k]));
    EXPECT_LE(worst, 3.0f / 255) << "JPEG at quality 100 on view " << i;
  }
  EXPECT_EQ(bracket_views(*col), bracket_views(*fipt));
  EXPECT_FALSE(bracket_views(*col).empty());
}

TEST(ColmapExport, ModelHasOnePinholePerDistinctIntrinsicsAndTheMeshAsPoints) {
  Scene s;
  s.mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {2, 2, 0}};
  for (int i = 0; i < 3; ++i) {
    View v;
    v.name = "v" + std::to_string(i);
    v.camera = {8, 6, i == 2 ? 9.0f : 7.0f, 7.0f, 4.0f, 3.0f, Mat4()};
    s.views.push_back(v);
  }
  ColmapModel m = colmap_model_of(s, ".png", 2);
  ASSERT_EQ(m.cameras.size(), 2u);
  EXPECT_EQ(m.cameras[1].params, (std::vector<double>{9, 7, 4, 3}));
  EXPECT_EQ(m.images[2].camera_id, 2u);
  EXPECT_EQ(m.images[1].name, "v1.png");
  // Identity c2w: COLMAP's identity quaternion and zero translation.
  EXPECT_EQ(m.images[0].qvec, (std::array<double, 4>{1, 0, 0, 0}));
  EXPECT_EQ(m.images[0].tvec, (std::array<double, 3>{0, 0, 0}));
  // 5 vertices, at most 2 points: every third vertex.
  ASSERT_EQ(m.points.size(), 2u);
  EXPECT_EQ(m.points[1].x, 1.0f);
  EXPECT_EQ(m.points[1].y, 1.0f);
}
