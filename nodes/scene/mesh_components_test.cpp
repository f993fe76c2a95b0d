// Objects from connected components: separate pieces become objects (largest first), vertices
// duplicated at one position join their triangles, and specks merge into one object.
#include "scene/mesh_components.h"

#include <gtest/gtest.h>

using namespace iif;
using namespace iif::scene;

namespace {

// A strip of `n` triangles starting at x0, each sharing an edge's vertices with the previous
// one, or (duplicate_vertices) with vertices of its own at the same positions.
void add_strip(Mesh& m, float x0, int n, bool duplicate_vertices = false) {
  uint32_t left0 = 0, left1 = 0;
  for (int i = 0; i < n; ++i) {
    const float x = x0 + float(i);
    if (duplicate_vertices || i == 0) {
      left0 = uint32_t(m.positions.size());
      left1 = left0 + 1;
      m.positions.push_back({x, 0, 0});
      m.positions.push_back({x, 1, 0});
    }
    uint32_t right0 = uint32_t(m.positions.size()), right1 = right0 + 1;
    m.positions.push_back({x + 1, 0, 0});
    m.positions.push_back({x + 1, 1, 0});
    m.triangles.push_back({left0, right0, left1});
    m.object_id.push_back(0);
    left0 = right0, left1 = right1;
  }
}

}  // namespace

TEST(MeshComponents, SeparatePiecesAreObjectsLargestFirst) {
  Mesh m;
  m.object_names = {"scene"};
  add_strip(m, 0, 20);    // 20 triangles
  add_strip(m, 100, 30);  // 30 triangles, apart
  EXPECT_EQ(objects_from_components(m), 2u);
  EXPECT_EQ(m.object_names, (std::vector<std::string>{"component_0", "component_1"}));
  for (size_t t = 0; t < 20; ++t) EXPECT_EQ(m.object_id[t], 1) << t;
  for (size_t t = 20; t < 50; ++t) EXPECT_EQ(m.object_id[t], 0) << t;
}

TEST(MeshComponents, VerticesAtOnePositionConnectAndSpecksMerge) {
  Mesh m;
  add_strip(m, 0, 20, /*duplicate_vertices=*/true);  // every triangle has its own vertices
  add_strip(m, 50, 3);                                // a speck
  add_strip(m, 80, 2);                                // another
  EXPECT_EQ(objects_from_components(m, 16), 3u);
  EXPECT_EQ(m.object_names, (std::vector<std::string>{"component_0", "small_components"}));
  for (size_t t = 0; t < 20; ++t) EXPECT_EQ(m.object_id[t], 0);
  for (size_t t = 20; t < 25; ++t) EXPECT_EQ(m.object_id[t], 1);
  // With no minimum every piece is its own object.
  EXPECT_EQ(objects_from_components(m, 1), 3u);
  EXPECT_EQ(m.num_objects(), 3u);
  EXPECT_EQ(m.object_id[20], 1);
  EXPECT_EQ(m.object_id[23], 2);
}
