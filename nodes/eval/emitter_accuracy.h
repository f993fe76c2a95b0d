// Accuracy of solved emitters against reference ones (the generator's truth, or another solve):
// how much light each emitting object gives off, and whether it sits on the right triangles.
//
// An emitter's power is taken as area x radiance per channel (the double-sided factor 2 pi is
// common to both sets and cancels in every ratio). Per object that emits in either set:
//   power_ratio[c] = solved power / reference power (channel c), and `luminance_ratio` on
//   Rec. 709 luminance; an object the reference does not light has ratio +inf (reported as
//   "spurious"), one the solve misses has ratio 0.
// Over the scene:
//   power_ratio        total solved / total reference luminance power
//   log_power_rmse     root mean square of ln(solved / reference) over the reference's emitting
//                      objects and the three channels (a missed object counts as ln(1e-3))
//   area_recall        fraction of the reference's emitting area the solve also emits from
//   power_precision    fraction of the solved luminance power on reference emitter triangles
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/math.h"
#include "render/path_tracer.h"
#include "scene/scene.h"

namespace iif {

struct EmitterObjectAccuracy {
  int32_t object = -1;
  std::string name;
  std::array<double, 3> solved_power{}, reference_power{};
  std::array<double, 3> power_ratio() const;
  double luminance_ratio() const;
};

struct EmitterAccuracy {
  std::vector<EmitterObjectAccuracy> objects;  // ascending object id
  double power_ratio = 0;
  double log_power_rmse = 0;
  double area_recall = 0;
  double power_precision = 0;
  size_t spurious_objects = 0, missed_objects = 0;
};

// Throws std::invalid_argument when a triangle index is outside the mesh or counts differ.
EmitterAccuracy emitter_accuracy(const Mesh& mesh, const Emitters& solved, const Emitters& reference);

}  // namespace iif
