// Loader building blocks: pose checks and convention conversions, downsampling, integer id
// maps from 8/16-bit PNG and float EXR, NaN policy, fingerprints.
#include "scene/load_common.h"

#include <unistd.h>

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <limits>

#include "core/image_io.h"
#include "scene/load_test_util.h"

namespace fs = std::filesystem;
using namespace iif;
using namespace iif::scene;

namespace {

using iif::scene::testing::error_of;


struct TempDir {
  fs::path p = fs::temp_directory_path() / ("iif_lc_" + std::to_string(::getpid()));
  TempDir() { fs::create_directories(p); }
  ~TempDir() { fs::remove_all(p); }
};

Mat4 rot_z(float a) {
  Mat4 m;
  m(0, 0) = std::cos(a);
  m(0, 1) = -std::sin(a);
  m(1, 0) = std::sin(a);
  m(1, 1) = std::cos(a);
  return m;
}

}  // namespace

TEST(Pose, AcceptsRotationsAndRefusesEverythingElse) {
  Mat4 ok = rot_z(0.7f);
  ok(0, 3) = 5;
  EXPECT_NO_THROW(check_pose(ok, 1e-3f, "t.json", "frame 0"));
  Mat4 m = ok;
  m(2, 1) = std::numeric_limits<float>::infinity();
  EXPECT_EQ(error_of([&] { check_pose(m, 1e-3f, "t.json", "frame 3"); }), "t.json: frame 3: pose has a non-finite entry");
  m = ok;
  m(3, 0) = 1;
  EXPECT_HAS(error_of([&] { check_pose(m, 1e-3f, "t.json", "frame 0"); }), "last row is not (0, 0, 0, 1)");
  m = ok;
  m(0, 1) += 0.01f;  // shear
  EXPECT_HAS(error_of([&] { check_pose(m, 1e-3f, "t.json", "frame 0"); }), "not orthonormal");
  EXPECT_NO_THROW(check_pose(m, 0.05f, "t.json", "frame 0"));  // within a looser tolerance
  m = ok;
  for (int i = 0; i < 3; ++i) m(i, 1) = 0;
  EXPECT_HAS(error_of([&] { check_pose(m, 1e-3f, "t.json", "frame 0"); }), "singular");
  m = ok;
  for (int i = 0; i < 3; ++i) m(i, 0) = -m(i, 0);
  EXPECT_HAS(error_of([&] { check_pose(m, 1e-3f, "t.json", "frame 0"); }), "reflection");
}

TEST(Pose, ConversionsMatchTheFilesRayFormulas) {
  Mat4 c = rot_z(0.3f);
  c(0, 3) = 1;
  c(1, 3) = 2;
  c(2, 3) = 3;
  const float f = 10, cx = 4, cy = 3, u = 1.5f, v = 5.25f;
  Camera cam;
  cam.fx = cam.fy = f;
  cam.cx = cx;
  cam.cy = cy;
  // FIPT: file ray (-(u - cx)/f, -(v - cy)/f, 1) rotated by the file's c2w.
  cam.c2w = fipt_to_opencv(c);
  Vec3f want = normalize(c.transform_vector({-(u - cx) / f, -(v - cy) / f, 1}));
  EXPECT_NEAR(dot(cam.ray(u, v).dir, want), 1.0f, 1e-6f);
  EXPECT_EQ(cam.ray(u, v).origin, c.translation());
  // OpenGL: ray ((u - cx)/f, -(v - cy)/f, -1).
  cam.c2w = opengl_to_opencv(c);
  want = normalize(c.transform_vector({(u - cx) / f, -(v - cy) / f, -1}));
  EXPECT_NEAR(dot(cam.ray(u, v).dir, want), 1.0f, 1e-6f);
  // Both conversions keep the pose a proper rotation.
  EXPECT_NO_THROW(check_pose(fipt_to_opencv(c), 1e-4f, "x", "y"));
  EXPECT_NO_THROW(check_pose(opengl_to_opencv(c), 1e-4f, "x", "y"));
}

TEST(Downsample, BoxAverageCropsTheRemainderAndIdsTakeTheMajority) {
  Image im(5, 3, 1);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 5; ++x) im.at(x, y) = float(10 * y + x);
  Image d = downsample_box(im, 2);
  ASSERT_EQ(d.width, 2);
  ASSERT_EQ(d.height, 1);
  EXPECT_FLOAT_EQ(d.at(0, 0), (0 + 1 + 10 + 11) / 4.0f);
  EXPECT_FLOAT_EQ(d.at(1, 0), (2 + 3 + 12 + 13) / 4.0f);
  std::vector<int32_t> ids{3, 3, 5, 7, 9,  //
                           3, 1, 7, 7, 9,  //
                           0, 0, 0, 0, 0};
  auto di = downsample_ids(ids, 5, 3, 2);
  EXPECT_EQ(di, (std::vector<int32_t>{3, 7}));
  Camera c;
  c.width = 5;
  c.height = 3;
  c.fx = 8;
  c.fy = 6;
  c.cx = 2.5f;
  c.cy = 1.5f;
  Camera dc = downsample_camera(c, 2);
  EXPECT_EQ(dc.width, 2);
  EXPECT_EQ(dc.height, 1);
  EXPECT_EQ(dc.fx, 4);
  EXPECT_EQ(dc.cx, 1.25f);
  EXPECT_EQ(downsample_box(im, 1).data, im.data);
}

TEST(IdMap, ReadsIntegersFromPng8Png16AndExr) {
  TempDir t;
  LoadReport rep;
  ImageU8 a(3, 2, 1);
  a.at(2, 1) = 200;
  write_image_u8(t.p / "a.png", a);
  IdMap m = read_id_map(t.p / "a.png", rep);
  EXPECT_EQ(m.width, 3);
  EXPECT_EQ(m.ids[5], 200);
  Image e(3, 2, 1, 17.0f);
  e.at(0, 0) = -1;
  write_image(t.p / "e.exr", e);
  m = read_id_map(t.p / "e.exr", rep);
  EXPECT_EQ(m.ids[0], -1);
  EXPECT_EQ(m.ids[1], 17);
  // 16-bit PNG: write with OIIO through a float image is 8-bit, so pack one by hand with python
  // when available; otherwise this part is skipped.
  if (fs::exists("/usr/bin/python3")) {
    std::string cmd = "/usr/bin/python3 -c \"import zlib,struct,sys\n"
                      "def chunk(t,d): return struct.pack('>I',len(d))+t+d+struct.pack('>I',zlib.crc32(t+d)&0xffffffff)\n"
                      "raw=b''.join(b'\\\\x00'+b''.join(struct.pack('>H',v) for v in row) for row in [[1000,2],[3,65535]])\n"
                      "png=b'\\\\x89PNG\\\\r\\\\n\\\\x1a\\\\n'+chunk(b'IHDR',struct.pack('>IIBBBBB',2,2,16,0,0,0,0))+chunk(b'IDAT',zlib.compress(raw))+chunk(b'IEND',b'')\n"
                      "open(sys.argv[1],'wb').write(png)\" " +
                      (t.p / "s.png").string();
    if (std::system(cmd.c_str()) == 0) {
      m = read_id_map(t.p / "s.png", rep);
      EXPECT_EQ(m.ids, (std::vector<int64_t>{1000, 2, 3, 65535}));
    }
  }
  // Mapping with an offset; out of range names the file and pixel.
  IdMap k{2, 1, {0, 3}};
  EXPECT_EQ(to_object_index(k, 1, 3, "k.png"), (std::vector<int32_t>{-1, 2}));
  EXPECT_HAS(error_of([&] { to_object_index(k, 0, 3, "k.png"); }), "k.png: object id out of range: pixel (1, 0) holds 3");
  EXPECT_HAS(error_of([&] { read_id_map(t.p / "none.exr", rep); }), "none.exr: file not found");
}

TEST(ImageRead, NanPolicyAndChannelHandling) {
  TempDir t;
  Image im(2, 2, 1, 0.25f);
  im.at(1, 1) = std::numeric_limits<float>::quiet_NaN();
  write_image(t.p / "n.exr", im);
  LoadReport rep;
  EXPECT_HAS(error_of([&] { read_image_checked(t.p / "n.exr", 3, NanPolicy::Refuse, rep); }), "n.exr: 1 NaN/Inf values");
  Image s = read_image_checked(t.p / "n.exr", 3, NanPolicy::Sanitize, rep);
  EXPECT_EQ(s.channels, 3);  // grey replicated
  EXPECT_EQ(s.at(1, 1, 2), 0.0f);
  EXPECT_EQ(s.at(0, 1, 1), 0.25f);
  EXPECT_EQ(rep.sanitized_values, 1u);
  write_image(t.p / "rg.exr", Image(2, 2, 2, 0.5f));
  EXPECT_HAS(error_of([&] { read_image_checked(t.p / "rg.exr", 3, NanPolicy::Refuse, rep); }),
             "has 2 channels, expected 3");
}

TEST(Fingerprint, DependsOnPathSizeAndMtimeAndToleratesMissingFiles) {
  TempDir t;
  std::ofstream(t.p / "a") << "one";
  Hash128 h1 = fingerprint_files({t.p / "a", t.p / "missing"});
  EXPECT_EQ(fingerprint_files({t.p / "a", t.p / "missing"}), h1);
  std::ofstream(t.p / "a") << "three";
  Hash128 h2 = fingerprint_files({t.p / "a", t.p / "missing"});
  EXPECT_NE(h1, h2);
  auto mt = fs::last_write_time(t.p / "a");
  std::ofstream(t.p / "a") << "other";  // same size
  fs::last_write_time(t.p / "a", mt + std::chrono::seconds(5));
  EXPECT_NE(fingerprint_files({t.p / "a", t.p / "missing"}), h2);
  EXPECT_NE(fingerprint_files({t.p / "b"}), fingerprint_files({t.p / "a"}));
  fs::create_directories(t.p / "d" / "e");
  std::ofstream(t.p / "d" / "e" / "x") << "1";
  std::ofstream(t.p / "d" / "y") << "1";
  EXPECT_EQ(files_under(t.p / "d").size(), 2u);
  EXPECT_TRUE(files_under(t.p / "nothing").empty());
}
