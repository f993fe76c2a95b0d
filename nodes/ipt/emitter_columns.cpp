#include "ipt/emitter_columns.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <unordered_map>

#include "core/union_find.h"

namespace iif::ipt {
namespace {

int32_t object_of(const Mesh& mesh, size_t t) { return t < mesh.object_id.size() ? mesh.object_id[t] : -1; }

}  // namespace

std::vector<UnobservedGroup> unobserved_groups(const Mesh& mesh, const std::vector<uint32_t>& observed_count,
                                               int max_per_object) {
  const size_t T = mesh.triangles.size();
  std::vector<uint32_t> cand;
  for (size_t t = 0; t < T; ++t)
    if ((t >= observed_count.size() || observed_count[t] == 0) && triangle_area(mesh, t) > 0) cand.push_back(uint32_t(t));
  if (cand.empty()) return {};
  // Weld vertices by position (meshes often repeat a corner per face): a quantised key per
  // vertex, cell 1e-6 of the scene's extent.
  Vec3f lo(1e30f), hi(-1e30f);
  for (const Vec3f& p : mesh.positions) {
    lo = vmin(lo, p);
    hi = vmax(hi, p);
  }
  const float cell = std::max(1e-6f * length(hi - lo), 1e-12f);
  auto key = [&](const Vec3f& p) {
    auto q = [&](float v, float l) { return uint64_t(int64_t(std::llround((v - l) / cell)) & 0x1fffff); };
    return q(p.x, lo.x) | q(p.y, lo.y) << 21 | q(p.z, lo.z) << 42;
  };
  UnionFind uf(cand.size());
  std::unordered_map<uint64_t, uint32_t> first_at;  // (welded vertex, object) -> candidate index
  first_at.reserve(cand.size() * 3);
  for (uint32_t i = 0; i < cand.size(); ++i) {
    const uint32_t t = cand[i];
    for (uint32_t v : mesh.triangles[t]) {
      if (v >= mesh.positions.size()) continue;
      uint64_t k = key(mesh.positions[v]) * 1000003ull ^ uint64_t(uint32_t(object_of(mesh, t)));
      auto [it, inserted] = first_at.emplace(k, i);
      if (!inserted && object_of(mesh, cand[it->second]) == object_of(mesh, t)) uf.unite(i, it->second);
    }
  }
  // Pieces per object.
  std::map<uint32_t, UnobservedGroup> pieces;  // root -> piece
  for (uint32_t i = 0; i < cand.size(); ++i) {
    auto& g = pieces[uf.find(i)];
    g.object = object_of(mesh, cand[i]);
    g.triangles.push_back(cand[i]);
    g.area += triangle_area(mesh, cand[i]);
  }
  std::map<int32_t, std::vector<UnobservedGroup>> by_object;
  for (auto& [root, g] : pieces) by_object[g.object].push_back(std::move(g));
  std::vector<UnobservedGroup> out;
  const size_t cap = size_t(std::max(max_per_object, 1));
  for (auto& [obj, list] : by_object) {
    std::stable_sort(list.begin(), list.end(), [](const auto& a, const auto& b) { return a.area > b.area; });
    for (size_t i = cap; i < list.size(); ++i) {  // the smallest pieces join the last kept one
      auto& last = list[cap - 1];
      last.triangles.insert(last.triangles.end(), list[i].triangles.begin(), list[i].triangles.end());
      last.area += list[i].area;
    }
    if (list.size() > cap) list.resize(cap);
    for (auto& g : list) {
      std::sort(g.triangles.begin(), g.triangles.end());
      out.push_back(std::move(g));
    }
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
    return a.object != b.object ? a.object < b.object : a.triangles.front() < b.triangles.front();
  });
  return out;
}

std::vector<uint32_t> columns_by_object(const Mesh& mesh, const std::vector<uint32_t>& triangles,
                                        std::vector<int32_t>& column_object) {
  column_object.clear();
  std::map<int32_t, uint32_t> column;
  std::vector<uint32_t> column_of(triangles.size());
  for (size_t i = 0; i < triangles.size(); ++i) {
    const int32_t obj = object_of(mesh, triangles[i]);
    auto [it, inserted] = column.emplace(obj, uint32_t(column_object.size()));
    if (inserted) column_object.push_back(obj);
    column_of[i] = it->second;
  }
  return column_of;
}

std::vector<int32_t> SolveColumns::smoothing_groups() const {
  std::vector<int32_t> g = column_object;
  for (size_t c = 0; c < g.size(); ++c)
    if (column_group[c] >= 0) g[c] = -2 - column_group[c];
  return g;
}

std::vector<float> SolveColumns::light_weights(const Mesh& mesh, float unobserved_share) const {
  // Selection probability of triangle i = weight_i x area_i / sum. Seen candidates: by area,
  // sharing 1 - unobserved_share. Never-observed pieces: each the same share of unobserved_share
  // (by area within the piece), so that a small panel is not starved of samples by a large
  // piece such as a room's unseen ceiling and walls (its column would be mostly noise).
  const size_t C = columns();
  std::vector<double> column_area(C, 0.0);
  for (size_t i = 0; i < triangles.size(); ++i) column_area[column_of[i]] += triangle_area(mesh, triangles[i]);
  double seen_area = 0;
  size_t pieces = 0;
  for (size_t c = 0; c < C; ++c) {
    if (column_group[c] < 0) seen_area += column_area[c];
    else pieces += column_area[c] > 0;
  }
  if (pieces == 0) return {};  // seen candidates only: plain area sampling
  const double share = seen_area > 0 ? double(unobserved_share) : 1.0;
  const double total = seen_area > 0 ? seen_area / (1.0 - share) : 1.0;  // the normalisation of the weighted areas
  std::vector<float> weights(triangles.size(), 1.0f);
  for (size_t i = 0; i < triangles.size(); ++i) {
    const uint32_t c = column_of[i];
    if (column_group[c] >= 0 && column_area[c] > 0) weights[i] = float(share / double(pieces) * total / column_area[c]);
  }
  return weights;
}

SolveColumns make_columns(const Mesh& mesh, const std::vector<uint32_t>& singles, const std::vector<Vec3f>& single_init,
                          bool by_object, const std::vector<UnobservedGroup>& groups,
                          const std::vector<Vec3f>& group_init) {
  SolveColumns sc;
  std::vector<std::pair<uint32_t, uint32_t>> tri_col;  // (triangle, column)
  std::vector<double> init_sum;
  std::vector<int> init_n;
  auto add_column = [&](int32_t object, int32_t group) {
    sc.column_object.push_back(object);
    sc.column_group.push_back(group);
    init_sum.insert(init_sum.end(), 3, 0.0);
    init_n.push_back(0);
    return uint32_t(sc.column_object.size() - 1);
  };
  std::map<int32_t, uint32_t> object_column;
  for (size_t i = 0; i < singles.size(); ++i) {
    const int32_t obj = object_of(mesh, singles[i]);
    uint32_t c;
    if (by_object) {
      auto it = object_column.find(obj);
      c = it != object_column.end() ? it->second : (object_column[obj] = add_column(obj, -1));
    } else {
      c = add_column(obj, -1);
    }
    tri_col.emplace_back(singles[i], c);
    if (i < single_init.size()) {
      for (int k = 0; k < 3; ++k) init_sum[3 * c + k] += single_init[i][k];
      init_n[c]++;
    }
  }
  for (size_t g = 0; g < groups.size(); ++g) {
    const uint32_t c = add_column(groups[g].object, int32_t(g));
    for (uint32_t t : groups[g].triangles) tri_col.emplace_back(t, c);
    if (g < group_init.size()) {
      for (int k = 0; k < 3; ++k) init_sum[3 * c + k] += group_init[g][k];
      init_n[c]++;
    }
  }
  std::sort(tri_col.begin(), tri_col.end());
  for (size_t i = 0; i < tri_col.size(); ++i) {
    if (i > 0 && tri_col[i].first == tri_col[i - 1].first)
      throw std::invalid_argument("make_columns: triangle " + std::to_string(tri_col[i].first) +
                                  " is a candidate twice");
    sc.triangles.push_back(tri_col[i].first);
    sc.column_of.push_back(tri_col[i].second);
  }
  sc.init.resize(sc.columns());
  for (size_t c = 0; c < sc.columns(); ++c)
    if (init_n[c])
      sc.init[c] = Vec3f(float(init_sum[3 * c] / init_n[c]), float(init_sum[3 * c + 1] / init_n[c]),
                         float(init_sum[3 * c + 2] / init_n[c]));
  return sc;
}

}  // namespace iif::ipt
