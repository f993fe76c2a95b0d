#include "synth/dataset.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "core/image_io.h"
#include "io/npy.h"
#include "render/ray_scene.h"
#include "synth/room.h"

namespace iif::synth {
namespace {
namespace fs = std::filesystem;

// The tiny preset, made once for the whole file.
class TinyScene : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("iif-synth-test-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    report_ = make_scene("tiny", dir_, 0);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static std::string name(int v) {
    char b[16];
    std::snprintf(b, sizeof b, "%03d_0001", v);
    return b;
  }
  static std::string text(const fs::path& p) {
    std::ifstream f(p);
    std::stringstream s;
    s << f.rdbuf();
    return s.str();
  }
  static inline fs::path dir_;
  static inline DatasetReport report_;
  const RoomPreset P = preset_by_name("tiny");
};

TEST_F(TinyScene, EveryFileOfTheLayoutIsThereWithTheRightShape) {
  EXPECT_EQ(report_.views, P.views);
  for (const char* f : {"scene.obj", "train/transforms.json", "train/Image/cam/exposure.npy",
                        "train/Image/cam/crf.npy", "train/IndexMA/object_ids.txt", "synth_report.json"})
    EXPECT_TRUE(fs::exists(dir_ / f)) << f;
  for (int v = 0; v < P.views; ++v) {
    const std::string n = name(v);
    ImageU8 ldr = read_image_u8(dir_ / "train/Image" / (n + ".png"));
    EXPECT_EQ(ldr.width, P.width);
    EXPECT_EQ(ldr.height, P.height);
    EXPECT_EQ(ldr.channels, 3);
    for (const char* folder : {"ImageHDR", "BaseCol", "Roughness", "Metallic", "Emit", "IndexMA"}) {
      Image im = read_image(dir_ / "train" / folder / (n + ".exr"));
      EXPECT_EQ(im.width, P.width) << folder;
      EXPECT_EQ(im.height, P.height) << folder;
      EXPECT_EQ(im.channels, 3) << folder;
    }
    for (const char* g : {"albedo", "roughness", "metallic"})
      for (int k = 0; k < 16; ++k) {
        char b[64];
        std::snprintf(b, sizeof b, "%s_%03d.png", n.c_str(), k);
        fs::path p = dir_ / "1_single_view_prediction/simulated" / g / b;
        ASSERT_TRUE(fs::exists(p)) << p;
        if (k == 0) {
          ImageU8 c = read_image_u8(p);
          EXPECT_EQ(c.width, P.width);
          EXPECT_EQ(c.channels, std::string(g) == "albedo" ? 3 : 1);
        }
      }
  }
  auto exposure = npy::read_float(dir_ / "train/Image/cam/exposure.npy", {P.views});
  for (float e : exposure) EXPECT_GT(e, 0.0f);
  auto crf = npy::read_float(dir_ / "train/Image/cam/crf.npy", {3, 1024});
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(crf[size_t(c) * 1024], 0.0f, 1e-6f);
    EXPECT_NEAR(crf[size_t(c) * 1024 + 1023], 1.0f, 1e-6f);
    for (int i = 1; i < 1024; ++i) EXPECT_GT(crf[size_t(c) * 1024 + i], crf[size_t(c) * 1024 + i - 1]);
  }
}

TEST_F(TinyScene, ObjFileHasOneGroupPerObjectAndTheRoomsTriangles) {
  SynthRoom room = make_room(0);
  std::istringstream in(text(dir_ / "scene.obj"));
  std::vector<Vec3f> v;
  std::vector<std::string> groups;
  std::vector<std::array<long, 3>> faces;
  std::vector<int> face_group;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream l(line);
    std::string tag;
    l >> tag;
    if (tag == "o") {
      std::string g;
      l >> g;
      groups.push_back(g);
    } else if (tag == "v") {
      Vec3f p;
      l >> p.x >> p.y >> p.z;
      v.push_back(p);
    } else if (tag == "f") {
      std::array<long, 3> f{};
      l >> f[0] >> f[1] >> f[2];
      faces.push_back(f);
      face_group.push_back(int(groups.size()) - 1);
    }
  }
  EXPECT_EQ(groups, room.mesh.object_names);
  ASSERT_EQ(faces.size(), room.mesh.triangles.size());
  // Same triangles, grouped by object in object order.
  std::map<int, std::vector<size_t>> by_object;
  for (size_t t = 0; t < room.mesh.triangles.size(); ++t) by_object[room.mesh.object_id[t]].push_back(t);
  size_t f = 0;
  for (auto& [obj, tris] : by_object)
    for (size_t t : tris) {
      EXPECT_EQ(face_group[f], obj);
      for (int k = 0; k < 3; ++k) {
        Vec3f a = v[size_t(faces[f][k] - 1)], b = room.mesh.positions[room.mesh.triangles[t][k]];
        EXPECT_LT(length(a - b), 1e-5f);
      }
      ++f;
    }
}

TEST_F(TinyScene, PosesInTheFiptConventionHitTheRecordedObjects) {
  SynthRoom room = make_room(0);
  RayScene rays(room.mesh);
  nlohmann::json tf = nlohmann::json::parse(text(dir_ / "train/transforms.json"));
  const double angle = tf.at("camera_angle_x").get<double>();
  EXPECT_NEAR(angle, P.fov_x_deg * M_PI / 180.0, 1e-5);
  ASSERT_EQ(tf.at("frames").size(), size_t(P.views));
  const float f = float(0.5 * P.width / std::tan(0.5 * angle));
  std::istringstream lines(text(dir_ / "train/IndexMA/object_ids.txt"));
  for (int v = 0; v < P.views; ++v) {
    const auto& fr = tf["frames"][size_t(v)];
    EXPECT_EQ(fr.at("file_path").get<std::string>(), "Image/" + name(v));
    Mat4 c2w;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) c2w(r, c) = fr["transform_matrix"][size_t(r)][size_t(c)].get<float>();
    Image ids = read_image(dir_ / "train/IndexMA" / (name(v) + ".exr"));
    std::set<int> present;
    int agree = 0, total = 0;
    for (int y = 0; y < P.height; ++y)
      for (int x = 0; x < P.width; ++x) {
        int id = int(ids.at(x, y, 0));
        EXPECT_EQ(float(id), ids.at(x, y, 0));
        if (id >= 0) present.insert(id);
        float u = x + 0.5f, w = y + 0.5f;
        Vec3f d{-(u - P.width / 2.0f) / f, -(w - P.height / 2.0f) / f, 1.0f};
        Hit h = rays.intersect({c2w.translation(), normalize(c2w.transform_vector(d))});
        ++total;
        agree += h.valid && room.mesh.object_id[h.prim] == id;
      }
    EXPECT_GE(agree, total - total / 200) << "view " << v;  // pixel-centre rays agree (float ties aside)
    std::string line;
    std::getline(lines, line);
    std::istringstream l(line);
    std::vector<int> listed;
    for (int id; l >> id;) listed.push_back(id);
    EXPECT_EQ(listed, std::vector<int>(present.begin(), present.end())) << "object_ids.txt line " << v;
  }
}

TEST_F(TinyScene, LdrIsTheCrfOfTheExposedHdr) {
  auto exposure = npy::read_float(dir_ / "train/Image/cam/exposure.npy", {P.views});
  Crf crf = synthetic_crf();
  size_t off = 0, n = 0, saturated_emitter = 0, emitter = 0;
  for (int v = 0; v < P.views; ++v) {
    Image hdr = read_image(dir_ / "train/ImageHDR" / (name(v) + ".exr"));
    ImageU8 ldr = read_image_u8(dir_ / "train/Image" / (name(v) + ".png"));
    Image emit = read_image(dir_ / "train/Emit" / (name(v) + ".exr"));
    for (int y = 0; y < P.height; ++y)
      for (int x = 0; x < P.width; ++x)
        for (int c = 0; c < 3; ++c) {
          int expect = quantize8(crf.apply(c, exposure[size_t(v)] * hdr.at(x, y, c)));
          off += std::abs(expect - int(ldr.at(x, y, c))) > 1;  // the EXR holds half floats
          ++n;
          bool inside = c == 0 && x > 0 && y > 0 && x + 1 < P.width && y + 1 < P.height;
          for (int dy = -1; inside && dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) inside &= emit.at(x + dx, y + dy, 0) > 5.0f;  // Le red >= 6
          if (inside) {  // well inside an emitter
            ++emitter;
            saturated_emitter += std::max({ldr.at(x, y, 0), ldr.at(x, y, 1), ldr.at(x, y, 2)}) >= 252;
          }
        }
  }
  EXPECT_LT(off, n / 500);
  EXPECT_EQ(saturated_emitter, emitter) << "emitters must saturate the LDR images";
  EXPECT_GT(report_.well_exposed_fraction, 0.7);
}

TEST_F(TinyScene, GroundTruthMapsAreInRangeAndMatchTheMaterials) {
  SynthRoom room = make_room(0);
  int checked = 0, mismatched = 0;
  for (int v = 0; v < P.views; ++v) {
    Image a = read_image(dir_ / "train/BaseCol" / (name(v) + ".exr"));
    Image r = read_image(dir_ / "train/Roughness" / (name(v) + ".exr"));
    Image m = read_image(dir_ / "train/Metallic" / (name(v) + ".exr"));
    Image ids = read_image(dir_ / "train/IndexMA" / (name(v) + ".exr"));
    for (int y = 0; y < P.height; ++y)
      for (int x = 0; x < P.width; ++x) {
        for (int c = 0; c < 3; ++c) {
          EXPECT_GE(a.at(x, y, c), 0.0f);
          EXPECT_LE(a.at(x, y, c), 0.96f);
        }
        EXPECT_GE(r.at(x, y, 0), 0.019f);
        EXPECT_LE(r.at(x, y, 0), 1.0f);
        int id = int(ids.at(x, y, 0));
        // Away from object boundaries (all 3x3 neighbours share the id), metallic is the object's.
        bool interior = x > 0 && y > 0 && x + 1 < P.width && y + 1 < P.height;
        for (int dy = -1; interior && dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) interior &= int(ids.at(x + dx, y + dy, 0)) == id;
        if (interior && id >= 0) {
          // Thin objects between pixel centres may still catch a sub-pixel sample: rare.
          ++checked;
          mismatched += std::fabs(m.at(x, y, 0) - room.materials->specs()[size_t(id)].metallic) > 2e-3f;
        }
      }
  }
  EXPECT_GT(checked, P.views * P.width * P.height / 2);
  EXPECT_LT(mismatched, checked / 100);
}

TEST(Dataset, DeterministicForASeed) {
  auto make = [](uint64_t seed) {
    DatasetOptions o;
    o.preset = preset_by_name("tiny");
    o.views = 2;
    o.seed = seed;
    o.priors.seed = seed;
    o.priors.K = 2;
    MemorySink sink;
    generate_dataset(o, sink);
    return sink.files;
  };
  auto a = make(5), b = make(5), c = make(6);
  ASSERT_EQ(a.size(), b.size());
  // OpenImageIO stamps EXR headers with the write time (capDate), so EXRs are compared by
  // their decoded pixels; every other file byte for byte.
  auto decode = [](const MemorySink::File& f) {
    fs::path p = fs::temp_directory_path() / ("iif-synth-det-" + std::to_string(::getpid()) + ".exr");
    std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(f.bytes.data()), std::streamsize(f.bytes.size()));
    Image im = read_image(p);
    fs::remove(p);
    return im.data;
  };
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].path, b[i].path);
    if (a[i].path.size() > 4 && a[i].path.substr(a[i].path.size() - 4) == ".exr")
      EXPECT_TRUE(decode(a[i]) == decode(b[i])) << a[i].path;
    else
      EXPECT_TRUE(a[i].bytes == b[i].bytes) << a[i].path;
  }
  ASSERT_EQ(a.size(), c.size());
  int differ = 0;
  for (size_t i = 0; i < a.size(); ++i) differ += a[i].bytes != c[i].bytes;
  EXPECT_GT(differ, int(a.size()) / 2);
}

TEST(Dataset, HdrInputPutsExrsIntoImage) {
  DatasetOptions o;
  o.preset = preset_by_name("tiny");
  o.views = 1;
  o.spp = 2;
  o.input = "hdr";
  o.write_priors = false;
  MemorySink sink;
  const DatasetReport hdr = generate_dataset(o, sink);
  EXPECT_TRUE(hdr.warnings.empty()) << "few samples bias the LDR only";
  EXPECT_FALSE(hdr.to_json().contains("warnings"));
  std::set<std::string> paths;
  for (auto& f : sink.files) paths.insert(f.path);
  EXPECT_TRUE(paths.count("train/Image/000_0001.exr"));
  EXPECT_TRUE(paths.count("train/ImageLDR/000_0001.png"));
  EXPECT_FALSE(paths.count("train/Image/000_0001.png"));
  for (auto& p : paths) EXPECT_NE(p.rfind("1_single_view_prediction", 0), 0u) << p;
  o.input = "png";
  EXPECT_THROW(generate_dataset(o, sink), std::invalid_argument);
}

TEST(Dataset, LdrFromFewSamplesIsAWarning) {
  DatasetOptions o;
  o.preset = preset_by_name("tiny");
  o.views = 1;
  o.write_priors = false;
  MemorySink sink;
  ASSERT_GE(o.preset.spp, kMinLdrSpp);
  EXPECT_TRUE(generate_dataset(o, sink).warnings.empty()) << "the tiny preset's own samples";
  o.spp = kMinLdrSpp - 1;
  const DatasetReport r = generate_dataset(o, sink);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("15 path-traced samples"), std::string::npos) << r.warnings[0];
  EXPECT_EQ(r.to_json().at("warnings").size(), 1u);
}

}  // namespace
}  // namespace iif::synth
