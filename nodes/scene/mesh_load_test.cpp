// Mesh loading: OBJ object ids from groups and materials (with and without a .mtl file),
// quads, faces before any group, PLY face properties, and the mesh checks.
#include "scene/mesh_load.h"

#include <unistd.h>

#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <set>

#include "io/ply.h"
#include "scene/load_test_util.h"

namespace fs = std::filesystem;
using namespace iif;
using namespace iif::scene;

namespace {

using iif::scene::testing::error_of;

struct TempDir {
  fs::path p = fs::temp_directory_path() / ("iif_mesh_" + std::to_string(::getpid()));
  TempDir() { fs::create_directories(p); }
  ~TempDir() { fs::remove_all(p); }
  fs::path write(const std::string& name, const std::string& text) const {
    std::ofstream(p / name) << text;
    return p / name;
  }
};


const char* kObj =
    "mtllib missing.mtl\n"
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\n"
    "f 1 2 5\n"                                  // before any group: object "default"
    "o table\nusemtl wood\nf 1 2 3 4\n"          // quad: two triangles
    "g lamp\nusemtl brass\nf 1 2 5\n"
    "o table\nusemtl brass\nf 2 3 5\n"           // table again: same object
    "usemtl wood\nf 3 4 5\n";

}  // namespace

TEST(ObjMesh, ObjectsFromGroupsInOrderOfFirstAppearance) {
  TempDir t;
  LoadReport rep;
  Mesh m = load_obj_mesh(t.write("a.obj", kObj), ObjectFrom::Group, rep);
  EXPECT_EQ(m.object_names, (std::vector<std::string>{"default", "table", "lamp"}));
  EXPECT_EQ(m.positions.size(), 5u);
  ASSERT_EQ(m.triangles.size(), 6u);
  EXPECT_EQ(m.object_id, (std::vector<int32_t>{0, 1, 1, 2, 1, 1}));
  // The quad's two triangles (tinyobjloader picks the diagonal) use exactly its four corners.
  std::set<uint32_t> corners(m.triangles[1].begin(), m.triangles[1].end());
  corners.insert(m.triangles[2].begin(), m.triangles[2].end());
  EXPECT_EQ(corners, (std::set<uint32_t>{0, 1, 2, 3}));
  EXPECT_EQ(rep.files.size(), 1u);
}

TEST(ObjMesh, ObjectsFromMaterialsWithoutTheMtlFile) {
  TempDir t;
  LoadReport rep;
  Mesh m = load_obj_mesh(t.write("a.obj", kObj), ObjectFrom::Material, rep);
  // usemtl names in order of first appearance; the face with no material is "default", last.
  EXPECT_EQ(m.object_names, (std::vector<std::string>{"wood", "brass", "default"}));
  EXPECT_EQ(m.object_id, (std::vector<int32_t>{2, 0, 0, 1, 1, 0}));
  for (const auto& w : rep.warnings) EXPECT_EQ(w.find("not found"), std::string::npos) << w;
}

TEST(ObjMesh, RefusesBadFiles) {
  TempDir t;
  LoadReport rep;
  EXPECT_EQ(error_of([&] { load_obj_mesh(t.p / "none.obj", ObjectFrom::Group, rep); }),
            (t.p / "none.obj").string() + ": file not found");
  auto p = t.write("nan.obj", "v 0 0 0\nv 1 0 1e40\nv 0 1 0\nf 1 2 3\n");
  EXPECT_HAS(error_of([&] { load_obj_mesh(p, ObjectFrom::Group, rep); }), "nan.obj: vertex 1 has a non-finite coordinate");
  p = t.write("idx.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  EXPECT_HAS(error_of([&] { load_obj_mesh(p, ObjectFrom::Group, rep); }), "idx.obj:");
  p = t.write("empty.obj", "# nothing\n");
  EXPECT_HAS(error_of([&] { load_obj_mesh(p, ObjectFrom::Group, rep); }), "empty.obj: empty mesh (no faces)");
}

TEST(PlyMesh, FacePropertyGivesObjectsAndNegativeIsUnlabeled) {
  TempDir t;
  std::vector<std::array<float, 3>> pos{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
  std::vector<std::array<uint32_t, 3>> tri{{0, 1, 2}, {1, 3, 2}, {0, 1, 3}};
  ply::write(t.p / "m.ply", ply::Format::BinaryLittleEndian, pos, tri, {{"label", {4, -1, 1}}});
  LoadReport rep;
  Mesh m = load_ply_mesh(t.p / "m.ply", "", rep);
  EXPECT_EQ(m.num_objects(), 6u);  // object_0 .. object_4, unlabeled
  EXPECT_EQ(m.object_names.back(), "unlabeled");
  EXPECT_EQ(m.object_id, (std::vector<int32_t>{4, 5, 1}));
  ply::write(t.p / "big.ply", ply::Format::Ascii, pos, tri, {{"object_id", {0, 70000, 1}}});
  EXPECT_HAS(error_of([&] { load_ply_mesh(t.p / "big.ply", "", rep); }), "big.ply: face property 'object_id' holds 70000");
  ply::write(t.p / "deg.ply", ply::Format::Ascii, pos, {{0, 1, 2}, {0, 0, 1}, {0, 1, 1}}, {});
  LoadReport rep2;
  Mesh d = load_ply_mesh(t.p / "deg.ply", "", rep2);
  EXPECT_EQ(d.triangles.size(), 1u);
  EXPECT_EQ(rep2.degenerate_triangles, 2u);
  EXPECT_EQ(d.object_names, (std::vector<std::string>{"scene"}));
}

TEST(FinalizeMesh, DropsDegenerateTrianglesAndChecksObjectIds) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {2, 0, 0}, {1e-4f, 1e-12f, 0}};
  m.triangles = {{0, 1, 2}, {0, 1, 3}, {0, 1, 4}, {2, 2, 1}};
  m.object_id = {0, 0, 0, 0};
  m.object_names = {"a"};
  LoadReport rep;
  finalize_mesh(m, "x.obj", rep);
  EXPECT_EQ(m.triangles.size(), 1u);
  EXPECT_EQ(rep.degenerate_triangles, 3u);
  Mesh bad = m;
  bad.object_id = {1};
  EXPECT_HAS(error_of([&] { finalize_mesh(bad, "x.obj", rep); }), "x.obj: triangle 0 has object id 1, out of range [0, 1)");
  bad = m;
  bad.triangles = {{0, 1, 7}};
  EXPECT_HAS(error_of([&] { finalize_mesh(bad, "x.obj", rep); }), "references vertex 7");
}
