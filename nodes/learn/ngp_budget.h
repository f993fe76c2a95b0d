// The distribution-matching budget derived from the scene (docs/fusion-training.md, "The
// budget rule"): the one place that turns a scene's training-ray count into a batch size and a
// temperature schedule, so that a plain run on a scene of any size trains a sound number of
// steps with temperatures that decay over the run.
//
// Published (docs/method.md §5.5): 41.4 M rays per epoch, batch 65536 = 632 steps per epoch, 10
// epochs, a temperature decay every 100 steps = 63 decays over the run. On a scene 1/67 of that
// size the same numbers give ~94 steps and no decay at all. The rule keeps what the published
// schedule means rather than its absolute numbers:
//   batch        = the power of two nearest rays_per_epoch / 150 (at least 150 steps per
//                  epoch: the field is step-limited on small scenes), clamped to [1024, 65536];
//   tau_interval = total steps / 63, at least 1 (the published number of decays).
// At published size it reproduces the published batch and interval exactly.
#pragma once
#include <cstdint>

namespace iif {

struct NgpBudget {
  int batch = 0;
  int tau_interval = 0;
  int64_t steps = 0;  // epochs x ceil(rays / batch)
};

inline constexpr int kBudgetStepsPerEpoch = 150;
inline constexpr int kBudgetTemperatureDecays = 63;
inline constexpr int kBudgetMinBatch = 1024, kBudgetMaxBatch = 65536;

// A positive `batch` / `tau_interval` is kept as given; kAutoBudget asks for the rule's value;
// tau_interval kNeverDecay (0) keeps its meaning of "never decay".
inline constexpr int kAutoBudget = -1, kNeverDecay = 0;
NgpBudget ngp_budget(int64_t rays_per_epoch, int epochs, int batch = kAutoBudget, int tau_interval = kAutoBudget);

}  // namespace iif
