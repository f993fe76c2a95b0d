// The albedo refinement must not do harm either (issue 13): the guard of ipt.albedo_refine.
//
// The per-cell corrections can fit the input's noise, or turn light the transport cache lacks
// into albedo texture, as the per-object fit can (ipt/fit_guard.h, whose split rule this
// reuses: every `stride`-th view held out, v % stride == stride / 2, or a seeded 1-in-stride
// subset of an object's observations where it has fewer than `min_pixels` in those views).
// The refinement runs on the training observations only; then, per object, the data loss of
// its held-out observations with the refined albedo is compared with the input albedo's, and
// the object keeps its corrections only below (1 - margin) x the input's loss, both over the
// held-out observations of the cells the refinement changed; otherwise every
// cell of the object goes back to the input value. A held-out observation's loss depends only
// on its own cell's correction, so the verdicts of the objects are independent.
#pragma once
#include <cstddef>
#include <vector>

#include "ipt/albedo_refine.h"
#include "ipt/fit_guard.h"

namespace iif::ipt {

struct RefineVerdict {
  size_t held_out = 0;                        // held-out observations of the object's changed cells
  size_t cells = 0;                           // cells the refinement changed (before the guard)
  double loss_input = 0, loss_refined = 0;    // mean held-out data loss per observation and channel
  bool kept = false;                          // the object keeps its corrections
};

struct GuardedRefinement {
  RefineResult result;                 // the corrections the guard keeps (cells of reverted objects removed)
  HoldoutSplit split;                  // indices into the observations
  std::vector<RefineVerdict> objects;  // per object; cells == 0: nothing to judge (kept stays false)
  size_t reverted_objects = 0;         // objects with corrections whose held-out loss did not fall
  double holdout_loss_input = 0, holdout_loss_final = 0;  // mean over every held-out observation and channel
};

// obs sorted by cell, as refine_cells needs; objects: the scene's object count (object ids are
// taken from the cell keys, RefinedAlbedoField's CellGrid::object_of).
GuardedRefinement refine_cells_guarded(const std::vector<RefineObservation>& obs, size_t objects,
                                       const MonotoneCrf& crf, const RefineOptions& o, const HoldoutOptions& h);

}  // namespace iif::ipt
