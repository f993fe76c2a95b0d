// Disjoint sets over 0..n-1 with path halving; the smaller index is a set's root, so the
// partition (and the order of the roots) does not depend on the order of the unions.
// Used for connected pieces of meshes (scene/mesh_components, ipt/emitter_columns).
#pragma once
#include <algorithm>
#include <cstdint>
#include <numeric>
#include <vector>

namespace iif {

struct UnionFind {
  std::vector<uint32_t> parent;
  explicit UnionFind(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  uint32_t find(uint32_t a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  }
  void unite(uint32_t a, uint32_t b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

}  // namespace iif
