#include "ipt/refine_guard.h"

#include <algorithm>
#include <cstddef>
#include <stdexcept>

#include "ipt/refined_albedo_field.h"

namespace iif::ipt {

namespace {

// The index of `cell` in res.cells, or -1 where the refinement left it at the input value.
ptrdiff_t corrected_index(const RefineResult& res, uint64_t cell) {
  auto it = std::lower_bound(res.cells.begin(), res.cells.end(), cell);
  return it != res.cells.end() && *it == cell ? it - res.cells.begin() : -1;
}

}  // namespace

GuardedRefinement refine_cells_guarded(const std::vector<RefineObservation>& obs, size_t objects,
                                       const MonotoneCrf& crf, const RefineOptions& o, const HoldoutOptions& h) {
  std::vector<uint32_t> view(obs.size());
  std::vector<int32_t> object(obs.size());
  for (size_t i = 0; i < obs.size(); ++i) {
    view[i] = obs[i].view;
    object[i] = CellGrid::object_of(obs[i].cell);
    if (object[i] < 0 || size_t(object[i]) >= objects)
      throw std::invalid_argument("refine_cells_guarded: observation " + std::to_string(i) + " has object " +
                                  std::to_string(object[i]) + ", the scene " + std::to_string(objects));
  }
  GuardedRefinement g;
  g.split = split_holdout(view, object, objects, h);
  std::vector<RefineObservation> train, held;
  train.reserve(g.split.train.size());
  held.reserve(g.split.held_out.size());
  for (uint32_t i : g.split.train) train.push_back(obs[i]);
  for (uint32_t i : g.split.held_out) held.push_back(obs[i]);  // still sorted by cell
  RefineResult res = refine_cells(train, crf, o);

  g.objects.assign(objects, {});
  for (uint64_t cell : res.cells) g.objects[size_t(CellGrid::object_of(cell))].cells++;
  // Held-out loss per object over the cells the refinement changed (runs of one cell), input
  // (d = 0) against the cell's correction. Held-out pixels of unchanged cells have equal losses
  // both ways: counting them would only dilute the verdict's margin.
  std::vector<double> loss_input(objects, 0), loss_refined(objects, 0);
  double unchanged_loss = 0;
  for (size_t a = 0; a < held.size();) {
    size_t b = a;
    while (b < held.size() && held[b].cell == held[a].cell) ++b;
    const size_t ob = size_t(CellGrid::object_of(held[a].cell));
    const ptrdiff_t k = corrected_index(res, held[a].cell);
    for (int c = 0; c < 3; ++c) {
      const double input = refine_objective(&held[a], b - a, c, 0.0, 0.0, crf, o);
      if (k < 0) {
        unchanged_loss += input;
        continue;
      }
      loss_input[ob] += input;
      loss_refined[ob] += refine_objective(&held[a], b - a, c, double(res.delta[size_t(k)][c]), 0.0, crf, o);
    }
    if (k >= 0) g.objects[ob].held_out += b - a;
    a = b;
  }
  std::vector<uint8_t> revert(objects, 0);
  double total_input = unchanged_loss, total_final = unchanged_loss;
  for (size_t ob = 0; ob < objects; ++ob) {
    RefineVerdict& v = g.objects[ob];
    if (v.held_out) {
      v.loss_input = loss_input[ob] / (3.0 * double(v.held_out));
      v.loss_refined = loss_refined[ob] / (3.0 * double(v.held_out));
    }
    if (v.cells) {
      // No held-out observation: nothing shows that the corrections help.
      v.kept = v.held_out > 0 && v.loss_refined < (1 - h.margin) * v.loss_input;
      if (!v.kept) revert[ob] = 1, ++g.reverted_objects;
    }
    total_input += loss_input[ob];
    total_final += v.kept ? loss_refined[ob] : loss_input[ob];
  }
  if (!held.empty()) {
    g.holdout_loss_input = total_input / (3.0 * double(held.size()));
    g.holdout_loss_final = total_final / (3.0 * double(held.size()));
  }
  if (g.reverted_objects) {
    RefineResult kept = res;
    kept.cells.clear();
    kept.delta.clear();
    for (size_t k = 0; k < res.cells.size(); ++k)
      if (!revert[size_t(CellGrid::object_of(res.cells[k]))]) {
        kept.cells.push_back(res.cells[k]);
        kept.delta.push_back(res.delta[k]);
      }
    res = std::move(kept);
  }
  g.result = std::move(res);
  return g;
}

}  // namespace iif::ipt
