#include "scene/mesh_components.h"

#include <algorithm>
#include <map>
#include <numeric>
#include <unordered_map>

#include "core/union_find.h"

namespace iif::scene {

size_t objects_from_components(Mesh& mesh, size_t min_triangles) {
  const size_t nv = mesh.positions.size();
  UnionFind uf(nv);
  // Weld vertices at bitwise-equal positions (+0 and -0 compare equal through the float value).
  std::map<std::array<float, 3>, uint32_t> first_at;
  for (uint32_t v = 0; v < nv; ++v) {
    const Vec3f& p = mesh.positions[v];
    std::array<float, 3> key{p.x + 0.0f, p.y + 0.0f, p.z + 0.0f};
    auto [it, inserted] = first_at.emplace(key, v);
    if (!inserted) uf.unite(v, it->second);
  }
  for (const auto& t : mesh.triangles) {
    uf.unite(t[0], t[1]);
    uf.unite(t[1], t[2]);
  }
  // Component of each triangle, numbered by first appearance; sizes.
  std::unordered_map<uint32_t, uint32_t> number_of_root;
  std::vector<uint32_t> comp(mesh.triangles.size());
  std::vector<size_t> size;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    uint32_t r = uf.find(mesh.triangles[t][0]);
    auto [it, inserted] = number_of_root.emplace(r, uint32_t(size.size()));
    if (inserted) size.push_back(0);
    comp[t] = it->second;
    ++size[it->second];
  }
  // Largest first; ties by first appearance, so the order is deterministic.
  std::vector<uint32_t> order(size.size());
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return size[a] > size[b]; });
  std::vector<int32_t> object_of(size.size(), -1);
  mesh.object_names.clear();
  bool any_small = false;
  for (uint32_t c : order) {
    if (size[c] < min_triangles && !mesh.object_names.empty()) {
      any_small = true;
      continue;
    }
    object_of[c] = int32_t(mesh.object_names.size());
    mesh.object_names.push_back("component_" + std::to_string(mesh.object_names.size()));
  }
  if (any_small) {
    int32_t small = int32_t(mesh.object_names.size());
    mesh.object_names.push_back("small_components");
    for (auto& o : object_of)
      if (o < 0) o = small;
  }
  mesh.object_id.resize(mesh.triangles.size());
  for (size_t t = 0; t < comp.size(); ++t) mesh.object_id[t] = object_of[comp[t]];
  return size.size();
}

}  // namespace iif::scene
