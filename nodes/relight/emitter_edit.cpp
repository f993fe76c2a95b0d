#include "relight/emitter_edit.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>

namespace iif {

namespace {
using nlohmann::json;

[[noreturn]] void fail(const std::string& path, const std::string& what) { throw std::invalid_argument(path + ": " + what); }

float number(const json& e, const char* key, const std::string& path, float min_value) {
  if (!e.contains(key) || !e[key].is_number()) fail(path + "." + key, "expected a number");
  float v = e[key].get<float>();
  if (!std::isfinite(v) || v < min_value) fail(path + "." + key, "expected a number >= " + std::to_string(min_value));
  return v;
}

Vec3f vec3(const json& e, const char* key, const std::string& path, bool non_negative) {
  if (!e.contains(key) || !e[key].is_array() || e[key].size() != 3) fail(path + "." + key, "expected 3 numbers");
  Vec3f v;
  for (int i = 0; i < 3; ++i) {
    if (!e[key][i].is_number()) fail(path + "." + key, "expected 3 numbers");
    v[i] = e[key][i].get<float>();
    if (!std::isfinite(v[i]) || (non_negative && v[i] < 0)) fail(path + "." + key, "expected 3 finite numbers >= 0");
  }
  return v;
}

// Emitted power per object (luminance x area, summed over its emitter triangles); objects
// without emitters are absent.
std::map<int32_t, double> power_per_object(const Mesh& mesh, const Emitters& emitters) {
  std::map<int32_t, double> power;
  for (size_t i = 0; i < emitters.triangles.size(); ++i) {
    uint32_t t = emitters.triangles[i];
    double p = double(luminance(emitters.radiance[i])) * triangle_area(mesh, t);
    if (p > 0) power[mesh.object_id.empty() ? 0 : mesh.object_id[t]] += p;
  }
  return power;
}

// Resolves what an edit acts on: exactly one of "object" (a name or an id of this scene) and
// "role" (a selection any scene has: see the header). Roles have a key of their own so that no
// object name can be mistaken for one, and a graph for any scene names no object.
int32_t object_ref(const json& e, const std::string& path, const Mesh& mesh, const Emitters& emitters,
                   std::string& note) {
  if (e.contains("object") == e.contains("role"))
    fail(path + ".object", "expected exactly one of object (a name or id) and role (all, brightest_emitter, dimmest_emitter)");
  if (e.contains("role")) {
    const json& r = e["role"];
    const std::string role = r.is_string() ? r.get<std::string>() : std::string();
    if (role == "all") return EmitterEdit::kAllObjects;
    if (role != "brightest_emitter" && role != "dimmest_emitter")
      fail(path + ".role", "expected all, brightest_emitter or dimmest_emitter");
    auto power = power_per_object(mesh, emitters);
    if (power.empty()) {
      note = path + ".role: no emitter in the scene, so '" + role + "' matches nothing; the edit does nothing";
      return EmitterEdit::kNoObject;
    }
    // std::map iterates ids in order and the comparisons are strict, so ties go to the lower id.
    auto best = power.begin();
    for (auto it = power.begin(); it != power.end(); ++it)
      if (role == "brightest_emitter" ? it->second > best->second : it->second < best->second) best = it;
    return best->first;
  }
  const json& o = e["object"];
  if (o.is_string()) {
    const std::string name = o.get<std::string>();
    for (size_t i = 0; i < mesh.object_names.size(); ++i)
      if (mesh.object_names[i] == name) return int32_t(i);
    fail(path + ".object", "no object named '" + name + "' (to select by role on any scene: \"role\": all, brightest_emitter, dimmest_emitter)");
  }
  if (o.is_number_integer() && o.get<int64_t>() >= 0 && o.get<size_t>() < mesh.num_objects()) return o.get<int32_t>();
  fail(path + ".object", "expected an object name or an id in [0, " + std::to_string(mesh.num_objects()) + ")");
}

// A point given absolutely (`key`) or relative to the mesh's bounding box (`key`_in_bounds).
Vec3f point(const json& e, const std::string& key, const std::string& path, const Mesh& mesh) {
  const std::string rel = key + "_in_bounds";
  if (e.contains(key) == e.contains(rel))
    fail(path + "." + key, "expected exactly one of " + key + " [x, y, z] and " + rel + " [fx, fy, fz]");
  if (e.contains(key)) return vec3(e, key.c_str(), path, false);
  if (mesh.positions.empty()) fail(path + "." + rel, "the mesh is empty");
  Vec3f f = vec3(e, rel.c_str(), path, false);
  Vec3f lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
  for (const Vec3f& p : mesh.positions)
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[a]), hi[a] = std::max(hi[a], p[a]);
  Vec3f out;
  for (int a = 0; a < 3; ++a) out[a] = lo[a] + f[a] * (hi[a] - lo[a]);
  return out;
}

// Unit icosphere: icosahedron subdivided `levels` times, vertices pushed onto the sphere.
void unit_icosphere(int levels, std::vector<Vec3f>& v, std::vector<std::array<uint32_t, 3>>& f) {
  const float t = (1.0f + std::sqrt(5.0f)) / 2.0f;
  v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
       {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : v) p = normalize(p);
  f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
       {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
       {3, 8, 9},  {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> mid;
    auto midpoint = [&](uint32_t a, uint32_t b) {
      auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back(normalize(v[a] + v[b]));
      return mid[key] = uint32_t(v.size() - 1);
    };
    std::vector<std::array<uint32_t, 3>> next;
    for (auto& tri : f) {
      uint32_t a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]), c = midpoint(tri[2], tri[0]);
      next.push_back({tri[0], a, c});
      next.push_back({tri[1], b, a});
      next.push_back({tri[2], c, b});
      next.push_back({a, b, c});
    }
    f = std::move(next);
  }
}

int32_t add_object(Mesh& m, const std::string& name) {
  m.object_names.push_back(name);
  return int32_t(m.object_names.size() - 1);
}
}  // namespace

std::vector<EmitterEdit> parse_emitter_edits(const json& edits, const Mesh& mesh, const Emitters& emitters) {
  std::vector<EmitterEdit> out;
  if (edits.is_null()) return out;
  if (!edits.is_array()) fail("edits", "expected an array of edit objects");
  for (size_t i = 0; i < edits.size(); ++i) {
    std::string path = "edits[" + std::to_string(i) + "]";
    const json& e = edits[i];
    if (!e.is_object() || !e.contains("op") || !e["op"].is_string())
      fail(path + ".op", "expected one of off, scale, set, area_light, point_light");
    std::string op = e["op"];
    EmitterEdit ed;
    if (op == "off") {
      ed.op = EmitterEdit::Op::Off;
      ed.object = object_ref(e, path, mesh, emitters, ed.note);
    } else if (op == "scale") {
      ed.op = EmitterEdit::Op::Scale;
      ed.object = object_ref(e, path, mesh, emitters, ed.note);
      ed.factor = number(e, "factor", path, 0.0f);
    } else if (op == "set") {
      ed.op = EmitterEdit::Op::Set;
      ed.object = object_ref(e, path, mesh, emitters, ed.note);
      ed.radiance = vec3(e, "radiance", path, true);
    } else if (op == "area_light") {
      ed.op = EmitterEdit::Op::AreaLight;
      ed.center = point(e, "center", path, mesh);
      ed.normal = vec3(e, "normal", path, false);
      if (length(ed.normal) < 1e-6f) fail(path + ".normal", "expected a non-zero vector");
      ed.normal = normalize(ed.normal);
      ed.radiance = vec3(e, "radiance", path, true);
      if (!e.contains("size")) fail(path + ".size", "expected [width, height] or a number");
      if (e["size"].is_number()) {
        ed.width = ed.height = number(e, "size", path, 1e-6f);
      } else if (e["size"].is_array() && e["size"].size() == 2 && e["size"][0].is_number() && e["size"][1].is_number()) {
        ed.width = e["size"][0].get<float>();
        ed.height = e["size"][1].get<float>();
        if (!(ed.width > 0) || !(ed.height > 0)) fail(path + ".size", "expected positive sizes");
      } else {
        fail(path + ".size", "expected [width, height] or a number");
      }
    } else if (op == "point_light") {
      ed.op = EmitterEdit::Op::PointLight;
      ed.center = point(e, "position", path, mesh);
      ed.radiance = vec3(e, "intensity", path, true);
      ed.radius = e.contains("radius") ? number(e, "radius", path, 1e-6f) : 0.02f;
    } else {
      fail(path + ".op", "unknown op '" + op + "' (expected off, scale, set, area_light, point_light)");
    }
    for (auto it = e.begin(); it != e.end(); ++it) {
      static const char* known[] = {"op", "object", "role", "factor", "radiance", "center", "normal", "size",
                                    "position", "intensity", "radius", "center_in_bounds", "position_in_bounds"};
      bool ok = false;
      for (const char* k : known) ok |= it.key() == k;
      if (!ok) fail(path + "." + it.key(), "unknown key");
    }
    out.push_back(ed);
  }
  return out;
}

EditedLighting apply_emitter_edits(const Mesh& mesh, const Emitters& emitters, const std::vector<EmitterEdit>& edits) {
  EditedLighting r;
  r.mesh = mesh;
  r.emitters = emitters;
  r.original_triangles = uint32_t(mesh.triangles.size());
  r.original_objects = int32_t(mesh.num_objects());
  int areas = 0, points = 0;
  auto object_of = [&](uint32_t tri) { return r.mesh.object_id.empty() ? 0 : r.mesh.object_id[tri]; };
  for (const EmitterEdit& e : edits) {
    switch (e.op) {
      case EmitterEdit::Op::Off:
      case EmitterEdit::Op::Scale:
      case EmitterEdit::Op::Set:
        for (size_t i = 0; i < r.emitters.triangles.size(); ++i) {
          uint32_t t = r.emitters.triangles[i];
          if (e.object == EmitterEdit::kNoObject) break;
          if (e.object != EmitterEdit::kAllObjects && object_of(t) != e.object) continue;
          Vec3f& le = r.emitters.radiance[i];
          le = e.op == EmitterEdit::Op::Off ? Vec3f(0.0f) : (e.op == EmitterEdit::Op::Scale ? le * e.factor : e.radiance);
        }
        break;
      case EmitterEdit::Op::AreaLight: {
        std::string name = "relight_area_";  // (appended: GCC 12 -Wrestrict false positive)
        name += std::to_string(areas++);
        int32_t obj = add_object(r.mesh, name);
        Frame fr(e.normal);
        Vec3f u = fr.t * (0.5f * e.width), v = fr.b * (0.5f * e.height);
        uint32_t base = uint32_t(r.mesh.positions.size());
        r.mesh.positions.insert(r.mesh.positions.end(), {e.center - u - v, e.center + u - v, e.center + u + v, e.center - u + v});
        // Wound so that the geometric normal is `normal` (t x b = n).
        for (auto tri : {std::array<uint32_t, 3>{base, base + 1, base + 2}, std::array<uint32_t, 3>{base, base + 2, base + 3}}) {
          r.mesh.triangles.push_back(tri);
          r.mesh.object_id.push_back(obj);
          r.emitters.triangles.push_back(uint32_t(r.mesh.triangles.size() - 1));
          r.emitters.radiance.push_back(e.radiance);
        }
        break;
      }
      case EmitterEdit::Op::PointLight: {
        std::string name = "relight_point_";
        name += std::to_string(points++);
        int32_t obj = add_object(r.mesh, name);
        std::vector<Vec3f> v;
        std::vector<std::array<uint32_t, 3>> f;
        unit_icosphere(2, v, f);
        uint32_t base = uint32_t(r.mesh.positions.size());
        for (const Vec3f& p : v) r.mesh.positions.push_back(e.center + p * e.radius);
        size_t first = r.mesh.triangles.size();
        float area = 0;
        for (auto tri : f) {
          std::array<uint32_t, 3> t{base + tri[0], base + tri[1], base + tri[2]};
          r.mesh.triangles.push_back(t);
          r.mesh.object_id.push_back(obj);
          area += triangle_area(r.mesh, r.mesh.triangles.size() - 1);
        }
        Vec3f le = e.radiance / (0.25f * area);
        for (size_t t = first; t < r.mesh.triangles.size(); ++t) {
          r.emitters.triangles.push_back(uint32_t(t));
          r.emitters.radiance.push_back(le);
        }
        break;
      }
    }
  }
  // Emitters switched off are dropped: they contribute nothing, and the path tracer's light
  // sampling is proportional to power anyway.
  Emitters kept;
  for (size_t i = 0; i < r.emitters.triangles.size(); ++i)
    if (max_component(r.emitters.radiance[i]) > 0) {
      kept.triangles.push_back(r.emitters.triangles[i]);
      kept.radiance.push_back(r.emitters.radiance[i]);
    }
  r.emitters = std::move(kept);
  return r;
}

}  // namespace iif
