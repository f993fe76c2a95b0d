#include "eval/emitter_accuracy.h"

#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <unordered_set>

namespace iif {
namespace {

double ratio(double solved, double reference) {
  if (reference > 0) return solved / reference;
  return solved > 0 ? std::numeric_limits<double>::infinity() : 1.0;
}

double luminance(const std::array<double, 3>& c) { return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]; }

void check(const Mesh& mesh, const Emitters& e, const char* which) {
  if (e.triangles.size() != e.radiance.size())
    throw std::invalid_argument(std::string(which) + " emitters: triangle and radiance counts differ");
  for (uint32_t t : e.triangles)
    if (t >= mesh.triangles.size())
      throw std::invalid_argument(std::string(which) + " emitters: triangle " + std::to_string(t) +
                                  " is outside the mesh (" + std::to_string(mesh.triangles.size()) + " triangles)");
}

}  // namespace

std::array<double, 3> EmitterObjectAccuracy::power_ratio() const {
  return {ratio(solved_power[0], reference_power[0]), ratio(solved_power[1], reference_power[1]),
          ratio(solved_power[2], reference_power[2])};
}

double EmitterObjectAccuracy::luminance_ratio() const { return ratio(luminance(solved_power), luminance(reference_power)); }

EmitterAccuracy emitter_accuracy(const Mesh& mesh, const Emitters& solved, const Emitters& reference) {
  check(mesh, solved, "solved");
  check(mesh, reference, "reference");
  std::map<int32_t, EmitterObjectAccuracy> by_object;
  auto entry = [&](uint32_t tri) -> EmitterObjectAccuracy& {
    const int32_t o = mesh.object_id.empty() ? 0 : mesh.object_id[tri];
    auto& e = by_object[o];
    e.object = o;
    if (e.name.empty()) e.name = size_t(o) < mesh.object_names.size() ? mesh.object_names[size_t(o)] : std::to_string(o);
    return e;
  };
  std::unordered_set<uint32_t> reference_tris, solved_tris;
  double reference_area = 0, recalled_area = 0, solved_lum = 0, precise_lum = 0;
  for (size_t i = 0; i < reference.triangles.size(); ++i) {
    const uint32_t t = reference.triangles[i];
    const double a = triangle_area(mesh, t);
    auto& e = entry(t);
    for (int c = 0; c < 3; ++c) e.reference_power[size_t(c)] += a * std::max(0.0f, reference.radiance[i][c]);
    reference_tris.insert(t);
  }
  for (size_t i = 0; i < solved.triangles.size(); ++i) {
    const uint32_t t = solved.triangles[i];
    const double a = triangle_area(mesh, t);
    auto& e = entry(t);
    std::array<double, 3> p{};
    for (int c = 0; c < 3; ++c) p[size_t(c)] = a * std::max(0.0f, solved.radiance[i][c]);
    for (int c = 0; c < 3; ++c) e.solved_power[size_t(c)] += p[size_t(c)];
    solved_lum += luminance(p);
    if (reference_tris.count(t)) precise_lum += luminance(p);
    if (luminance(p) > 0) solved_tris.insert(t);
  }
  for (uint32_t t : reference_tris) {
    const double a = triangle_area(mesh, t);
    reference_area += a;
    if (solved_tris.count(t)) recalled_area += a;
  }

  EmitterAccuracy out;
  double total_solved = 0, total_reference = 0, sq = 0;
  size_t terms = 0;
  for (auto& [o, e] : by_object) {
    total_solved += luminance(e.solved_power);
    total_reference += luminance(e.reference_power);
    if (luminance(e.reference_power) <= 0) {
      out.spurious_objects += luminance(e.solved_power) > 0;
    } else {
      out.missed_objects += luminance(e.solved_power) <= 0;
      for (int c = 0; c < 3; ++c) {
        if (e.reference_power[size_t(c)] <= 0) continue;
        const double r = std::max(e.solved_power[size_t(c)] / e.reference_power[size_t(c)], 1e-3);
        sq += std::log(r) * std::log(r);
        ++terms;
      }
    }
    out.objects.push_back(e);
  }
  out.power_ratio = ratio(total_solved, total_reference);
  out.log_power_rmse = terms ? std::sqrt(sq / double(terms)) : 0.0;
  out.area_recall = reference_area > 0 ? recalled_area / reference_area : 1.0;
  out.power_precision = solved_lum > 0 ? precise_lum / solved_lum : 1.0;
  return out;
}

}  // namespace iif
