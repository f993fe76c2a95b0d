#include "core/rng.h"

#include <cmath>

namespace iif {

float Pcg32::normal() {
  float u1 = 1.0f - uniform();  // (0, 1]
  float u2 = uniform();
  return std::sqrt(-2.0f * std::log(u1)) * std::cos(6.28318530717958647692f * u2);
}

}  // namespace iif
