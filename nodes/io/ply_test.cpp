// PLY reader/writer: hand-written ASCII and big-endian binary files (bytes packed in the test,
// independent of the writer), writer round trips in all three formats, and every refusal.
#include "io/ply.h"

#include <unistd.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <string>

namespace fs = std::filesystem;
using namespace iif::ply;

namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const PlyError& e) {
    return e.what();
  }
  return "";
}

PlyMesh decode_str(const std::string& s, const std::string& name = "m.ply") {
  return decode(reinterpret_cast<const unsigned char*>(s.data()), s.size(), name);
}

const std::string kAsciiQuad =
    "ply\r\n"
    "format ascii 1.0\r\n"
    "comment a quad and a triangle, with colours, a label and an edge element\r\n"
    "element vertex 5\r\n"
    "property double x\r\nproperty double y\r\nproperty double z\r\n"
    "property uchar red\r\nproperty uchar green\r\nproperty uchar blue\r\n"
    "element face 2\r\n"
    "property uchar flags\r\n"
    "property list uchar int vertex_indices\r\n"
    "property ushort label\r\n"
    "element edge 1\r\nproperty int vertex1\r\nproperty int vertex2\r\n"
    "end_header\r\n"
    "0 0 0 255 0 0\r\n1 0 0 0 255 0\r\n1 1 0 0 0 255\r\n0 1 0 9 9 9\r\n0.5 0.5 1.25 1 2 3\r\n"
    "7 4 0 1 2 3 12\r\n"
    "0 3 0 1 4 3\r\n"
    "0 1\r\n";

void put_be(std::string& s, const void* p, size_t n) {
  const auto* b = static_cast<const unsigned char*>(p);
  // This test runs on little-endian hosts (x86-64, aarch64): reverse to big-endian.
  for (size_t k = 0; k < n; ++k) s.push_back(char(b[n - 1 - k]));
}

}  // namespace

TEST(Ply, ReadsAsciiWithQuadsExtraPropertiesAndElements) {
  PlyMesh m = decode_str(kAsciiQuad);
  EXPECT_EQ(m.format, Format::Ascii);
  ASSERT_EQ(m.positions.size(), 5u);
  EXPECT_FLOAT_EQ(m.positions[4][2], 1.25f);
  EXPECT_EQ(m.face_count, 2u);
  ASSERT_EQ(m.triangles.size(), 3u);  // quad -> 2 fan triangles + 1
  EXPECT_EQ(m.triangles[0], (std::array<uint32_t, 3>{0, 1, 2}));
  EXPECT_EQ(m.triangles[1], (std::array<uint32_t, 3>{0, 2, 3}));
  EXPECT_EQ(m.triangles[2], (std::array<uint32_t, 3>{0, 1, 4}));
  EXPECT_EQ(m.triangle_face, (std::vector<uint32_t>{0, 0, 1}));
  EXPECT_EQ(m.face_properties.at("label"), (std::vector<double>{12, 3}));
  EXPECT_EQ(m.face_properties.at("flags"), (std::vector<double>{7, 0}));
}

TEST(Ply, ReadsHandPackedBigEndianBinary) {
  std::string s =
      "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar uint vertex_indices\nproperty short object_id\nend_header\n";
  float v[9] = {0, 0, 0, 2, 0, 0, 0, 3, -1.5f};
  for (float f : v) put_be(s, &f, 4);
  s.push_back(3);
  for (uint32_t i : {2u, 0u, 1u}) put_be(s, &i, 4);
  int16_t id = -7;
  put_be(s, &id, 2);
  PlyMesh m = decode_str(s);
  EXPECT_EQ(m.format, Format::BinaryBigEndian);
  ASSERT_EQ(m.positions.size(), 3u);
  EXPECT_FLOAT_EQ(m.positions[1][0], 2.0f);
  EXPECT_FLOAT_EQ(m.positions[2][2], -1.5f);
  ASSERT_EQ(m.triangles.size(), 1u);
  EXPECT_EQ(m.triangles[0], (std::array<uint32_t, 3>{2, 0, 1}));
  EXPECT_EQ(m.face_properties.at("object_id")[0], -7.0);
}

TEST(Ply, WriterRoundTripsAllFormats) {
  auto dir = fs::temp_directory_path() / ("iif_ply_test_" + std::to_string(::getpid()));
  std::vector<std::array<float, 3>> pos{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0.1f, 0.2f, 1e-7f}};
  std::vector<std::array<uint32_t, 3>> tri{{0, 1, 2}, {0, 2, 3}};
  for (Format f : {Format::Ascii, Format::BinaryLittleEndian, Format::BinaryBigEndian}) {
    std::string name = "m";  // (not "m" + to_string(...): GCC 12 warns falsely on that, -Wrestrict)
    name += std::to_string(int(f));
    name += ".ply";
    auto p = dir / name;
    write(p, f, pos, tri, {{"object_id", {5, -1}}});
    PlyMesh m = read(p);
    EXPECT_EQ(m.format, f);
    EXPECT_EQ(m.positions, pos);
    EXPECT_EQ(m.triangles, tri);
    EXPECT_EQ(m.face_properties.at("object_id"), (std::vector<double>{5, -1}));
  }
  fs::remove_all(dir);
}

TEST(Ply, RefusesBadFilesNamingThem) {
  EXPECT_EQ(error_of([] { read("/nonexistent/scans/mesh.ply"); }), "/nonexistent/scans/mesh.ply: file not found");
  EXPECT_NE(error_of([] { decode_str("obj\n", "x.ply"); }).find("x.ply: not a PLY file"), std::string::npos);
  EXPECT_NE(error_of([] { decode_str("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n", "h.ply"); })
                .find("no 'end_header'"),
            std::string::npos);
  std::string s = kAsciiQuad;
  s.replace(s.find("0 3 0 1 4 3"), 11, "0 3 0 1 9 3");  // vertex 9 of 5
  auto msg = error_of([&] { decode_str(s, "r.ply"); });
  EXPECT_NE(msg.find("r.ply: face 1 references vertex 9, but the file has 5 vertices"), std::string::npos) << msg;
  s = kAsciiQuad.substr(0, kAsciiQuad.size() - 8);  // cut into the face list
  msg = error_of([&] { decode_str(s, "t.ply"); });
  EXPECT_NE(msg.find("truncated"), std::string::npos) << msg;
  s = kAsciiQuad;
  s.replace(s.find("property double z"), 17, "property double w");
  msg = error_of([&] { decode_str(s, "z.ply"); });
  EXPECT_NE(msg.find("lacks x, y, z"), std::string::npos) << msg;
  s = kAsciiQuad;
  s.replace(s.find("7 4 0 1 2 3"), 11, "7 2 0 1 2 3");  // a two-vertex face (then garbage)
  msg = error_of([&] { decode_str(s, "d.ply"); });
  EXPECT_NE(msg.find("d.ply: face 0 has 2 vertices"), std::string::npos) << msg;
  s = kAsciiQuad;
  s.replace(s.find("property ushort label"), 21, "property quad label");
  msg = error_of([&] { decode_str(s, "q.ply"); });
  EXPECT_NE(msg.find("unknown property type 'quad'"), std::string::npos) << msg;
  s = kAsciiQuad + "5 5\r\n";
  EXPECT_NE(error_of([&] { decode_str(s); }).find("trailing data"), std::string::npos);
  s = kAsciiQuad;
  s.replace(s.find("0.5 0.5 1.25"), 12, "0.5 abc 1.25");
  EXPECT_NE(error_of([&] { decode_str(s); }).find("bad number 'abc'"), std::string::npos);
}
