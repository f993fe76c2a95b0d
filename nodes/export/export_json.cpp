#include "export/export_json.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "core/rng.h"

namespace iif {

namespace {
using nlohmann::json;

json vec3(const Vec3f& v) { return json::array({v.x, v.y, v.z}); }

json parameters_for(const json& params, size_t id, const std::string& name) {
  if (params.is_array() && id < params.size()) return params[id];
  if (params.is_object() && params.contains(name)) return params[name];
  return nullptr;
}
}  // namespace

json make_export_json(const ExportJsonInputs& in) {
  if (!in.mesh || !in.field) throw std::invalid_argument("export json: mesh and material field are required");
  const Mesh& mesh = *in.mesh;
  size_t nobj = mesh.num_objects(), ntri = mesh.triangles.size();
  std::vector<double> area(nobj, 0.0), weight(nobj, 0.0), rough(nobj, 0.0), metal(nobj, 0.0);
  std::vector<Vec3f> albedo(nobj, Vec3f(0.0f));
  std::vector<size_t> tris(nobj, 0);
  std::vector<float> tarea(ntri);
  double total_area = 0;
  for (size_t t = 0; t < ntri; ++t) total_area += (tarea[t] = triangle_area(mesh, t));

  // Stratified surface points: count per triangle proportional to area, at least one.
  std::vector<Vec3f> pts;
  std::vector<int32_t> objs;
  std::vector<float> w;
  Pcg32 rng(0x5eed, 7);
  for (size_t t = 0; t < ntri; ++t) {
    int32_t o = mesh.object_id.empty() ? 0 : mesh.object_id[t];
    if (o < 0 || size_t(o) >= nobj) continue;
    tris[o] += 1;
    area[o] += tarea[t];
    int n = std::max(1, int(std::lround(total_area > 0 ? in.samples * tarea[t] / total_area : 1)));
    const auto& tri = mesh.triangles[t];
    Vec3f p0 = mesh.positions[tri[0]], e1 = mesh.positions[tri[1]] - p0, e2 = mesh.positions[tri[2]] - p0;
    for (int i = 0; i < n; ++i) {
      float a = rng.uniform(), b = rng.uniform();
      if (a + b > 1) {
        a = 1 - a;
        b = 1 - b;
      }
      pts.push_back(p0 + e1 * a + e2 * b);
      objs.push_back(o);
      w.push_back(tarea[t] / float(n));
    }
  }
  std::vector<MaterialSample> ms(pts.size());
  if (!pts.empty()) in.field->query(-1, pts.data(), objs.data(), pts.size(), ms.data());
  for (size_t i = 0; i < ms.size(); ++i) {
    size_t o = size_t(objs[i]);
    albedo[o] += ms[i].albedo * w[i];
    rough[o] += ms[i].roughness * w[i];
    metal[o] += ms[i].metallic * w[i];
    weight[o] += w[i];
  }

  std::vector<bool> emitting(nobj, false);
  json emitters = json::array();
  if (in.emitters) {
    for (size_t e = 0; e < in.emitters->triangles.size(); ++e) {
      uint32_t t = in.emitters->triangles[e];
      if (t >= ntri) throw std::invalid_argument("export json: emitter triangle " + std::to_string(t) + " out of range");
      int32_t o = mesh.object_id.empty() ? 0 : mesh.object_id[t];
      if (o >= 0 && size_t(o) < nobj) emitting[o] = true;
      Vec3f le = in.emitters->radiance[e];
      // Power of a double-sided Lambertian emitter: 2 sides x pi x area x radiance.
      emitters.push_back({{"triangle", t}, {"object", o}, {"radiance", vec3(le)}, {"area", tarea[t]},
                          {"power", vec3(le * (2.0f * kPi * tarea[t]))}});
    }
  }

  json objects = json::array();
  for (size_t o = 0; o < nobj; ++o) {
    double wsum = weight[o] > 0 ? weight[o] : 1.0;
    json obj = {{"id", o},
                {"name", mesh.object_names[o]},
                {"triangles", tris[o]},
                {"area", area[o]},
                {"albedo_mean", vec3(albedo[o] / float(wsum))},
                {"roughness_mean", rough[o] / wsum},
                {"metallic_mean", metal[o] / wsum},
                {"emitting", bool(emitting[o])}};
    json p = parameters_for(in.object_parameters, o, mesh.object_names[o]);
    if (!p.is_null()) obj["parameters"] = p;
    objects.push_back(obj);
  }

  json crf = nullptr;
  if (in.crf && !in.crf->empty()) {
    json curves = json::array();
    for (int c = 0; c < 3; ++c) curves.push_back(in.crf->curve[c].empty() ? in.crf->curve[0] : in.crf->curve[c]);
    crf = {{"samples", in.crf->curve[0].size()}, {"curves", curves}};
  }
  return {{"format", "iif.reconstruction"}, {"version", 1},        {"objects", objects},
          {"emitters", emitters},           {"crf", crf},           {"metrics", in.metrics}};
}

namespace {
[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw std::invalid_argument(path + ": " + what);
}
void need_number(const json& j, const std::string& path, bool non_negative = false) {
  if (!j.is_number()) fail(path, "expected a number");
  if (!std::isfinite(j.get<double>())) fail(path, "expected a finite number");
  if (non_negative && j.get<double>() < 0) fail(path, "expected a number >= 0");
}
void need_vec3(const json& j, const std::string& path) {
  if (!j.is_array() || j.size() != 3) fail(path, "expected 3 numbers");
  for (int i = 0; i < 3; ++i) need_number(j[i], path + "[" + std::to_string(i) + "]");
}
const json& member(const json& j, const char* key, const std::string& path) {
  if (!j.is_object() || !j.contains(key)) fail(path + "." + key, "missing");
  return j.at(key);
}
}  // namespace

void validate_export_json(const json& doc) {
  if (!doc.is_object()) fail("$", "expected an object");
  if (member(doc, "format", "$") != "iif.reconstruction") fail("$.format", "expected \"iif.reconstruction\"");
  if (member(doc, "version", "$") != 1) fail("$.version", "expected 1");
  const json& objects = member(doc, "objects", "$");
  if (!objects.is_array()) fail("$.objects", "expected an array");
  for (size_t i = 0; i < objects.size(); ++i) {
    std::string p = "$.objects[" + std::to_string(i) + "]";
    const json& o = objects[i];
    if (member(o, "id", p) != i) fail(p + ".id", "expected " + std::to_string(i));
    if (!member(o, "name", p).is_string()) fail(p + ".name", "expected a string");
    need_number(member(o, "triangles", p), p + ".triangles", true);
    need_number(member(o, "area", p), p + ".area", true);
    need_vec3(member(o, "albedo_mean", p), p + ".albedo_mean");
    need_number(member(o, "roughness_mean", p), p + ".roughness_mean", true);
    need_number(member(o, "metallic_mean", p), p + ".metallic_mean", true);
    if (!member(o, "emitting", p).is_boolean()) fail(p + ".emitting", "expected true or false");
  }
  const json& emitters = member(doc, "emitters", "$");
  if (!emitters.is_array()) fail("$.emitters", "expected an array");
  for (size_t i = 0; i < emitters.size(); ++i) {
    std::string p = "$.emitters[" + std::to_string(i) + "]";
    const json& e = emitters[i];
    need_number(member(e, "triangle", p), p + ".triangle", true);
    const json& obj = member(e, "object", p);
    if (!obj.is_number_integer() || obj.get<int64_t>() < 0 || obj.get<size_t>() >= objects.size())
      fail(p + ".object", "expected an object index in [0, " + std::to_string(objects.size()) + ")");
    need_vec3(member(e, "radiance", p), p + ".radiance");
    need_number(member(e, "area", p), p + ".area", true);
    need_vec3(member(e, "power", p), p + ".power");
  }
  const json& crf = member(doc, "crf", "$");
  if (!crf.is_null()) {
    size_t n = member(crf, "samples", "$.crf").get<size_t>();
    const json& curves = member(crf, "curves", "$.crf");
    if (!curves.is_array() || curves.size() != 3) fail("$.crf.curves", "expected 3 curves");
    for (int c = 0; c < 3; ++c) {
      std::string p = "$.crf.curves[" + std::to_string(c) + "]";
      if (!curves[c].is_array() || curves[c].size() != n) fail(p, "expected " + std::to_string(n) + " numbers");
      double prev = -1e30;
      for (size_t i = 0; i < n; ++i) {
        need_number(curves[c][i], p + "[" + std::to_string(i) + "]");
        double v = curves[c][i].get<double>();
        if (v < prev - 1e-6) fail(p + "[" + std::to_string(i) + "]", "curve must be non-decreasing");
        prev = v;
      }
    }
  }
  const json& metrics = member(doc, "metrics", "$");
  if (!metrics.is_object()) fail("$.metrics", "expected an object");
  for (auto it = metrics.begin(); it != metrics.end(); ++it)
    if (!it.value().is_number() && !it.value().is_null()) fail("$.metrics." + it.key(), "expected a number");
}

}  // namespace iif
