#include "learn/ngp_budget.h"

#include <algorithm>
#include <cmath>

namespace iif {

NgpBudget ngp_budget(int64_t rays_per_epoch, int epochs, int batch, int tau_interval) {
  NgpBudget b;
  const int64_t rays = std::max<int64_t>(rays_per_epoch, 1);
  if (batch > 0) {
    b.batch = batch;
  } else {
    // Nearest power of two in log space, then clamped.
    const double target = double(rays) / kBudgetStepsPerEpoch;
    const double e = std::round(std::log2(std::max(target, 1.0)));
    b.batch = int(std::clamp(std::exp2(e), double(kBudgetMinBatch), double(kBudgetMaxBatch)));
  }
  b.steps = int64_t(std::max(epochs, 0)) * ((rays + b.batch - 1) / b.batch);
  if (tau_interval == kNeverDecay) {
    b.tau_interval = 0;
  } else if (tau_interval > 0) {
    b.tau_interval = tau_interval;
  } else {
    b.tau_interval = int(std::max<int64_t>(1, (b.steps + kBudgetTemperatureDecays / 2) / kBudgetTemperatureDecays));
  }
  return b;
}

}  // namespace iif
