#include "scene/mesh_load.h"

#include <tiny_obj_loader.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "io/ply.h"

namespace fs = std::filesystem;

namespace iif::scene {
namespace {

std::string read_text(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) fail(path, "file not found");
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "cannot open for reading");
  std::stringstream ss;
  ss << in.rdbuf();
  if (in.bad()) fail(path, "read error");
  return ss.str();
}

// Distinct `usemtl` names in order of first appearance, as an .mtl text that declares them,
// so that tinyobjloader assigns material ids without needing the real .mtl file. tinyobjloader
// reads material text only at an `mtllib` line, so the OBJ text gets one at its top and its own
// `mtllib` lines are commented out.
std::string prepare_obj(const std::string& obj, std::string& mtl) {
  std::istringstream in(obj);
  std::string line, out = "mtllib iif_materials.mtl\n";
  out.reserve(obj.size() + 64);
  std::map<std::string, bool> seen;
  while (std::getline(in, line)) {
    size_t i = line.find_first_not_of(" \t");
    if (i != std::string::npos && line.compare(i, 7, "mtllib ") == 0) {
      out += "# " + line + "\n";
      continue;
    }
    out += line;
    out += '\n';
    if (i == std::string::npos || line.compare(i, 7, "usemtl ") != 0) continue;
    std::string name = line.substr(i + 7);
    while (!name.empty() && (name.back() == '\r' || name.back() == ' ' || name.back() == '\t')) name.pop_back();
    size_t j = name.find_first_not_of(" \t");
    name = j == std::string::npos ? "" : name.substr(j);
    if (name.empty() || seen[name]) continue;
    seen[name] = true;
    mtl += "newmtl " + name + "\n";
  }
  return out;
}

}  // namespace

Mesh load_obj_mesh(const fs::path& path, ObjectFrom from, LoadReport& report) {
  std::string text = read_text(path);
  report.files.push_back(path);
  tinyobj::ObjReader reader;
  tinyobj::ObjReaderConfig cfg;
  cfg.triangulate = true;
  cfg.vertex_color = false;
  std::string mtl;
  std::string prepared = prepare_obj(text, mtl);
  if (!reader.ParseFromString(prepared, mtl, cfg))
    fail(path, "cannot parse OBJ: " + reader.Error());
  if (!reader.Warning().empty()) {
    std::string w = reader.Warning();
    if (w.size() > 500) w = w.substr(0, 500) + "...";
    report.warn(path.string() + ": " + w);
  }
  const auto& attrib = reader.GetAttrib();
  Mesh mesh;
  mesh.positions.resize(attrib.vertices.size() / 3);
  for (size_t v = 0; v < mesh.positions.size(); ++v)
    mesh.positions[v] = {attrib.vertices[3 * v], attrib.vertices[3 * v + 1], attrib.vertices[3 * v + 2]};

  std::map<std::string, int32_t> index_of;
  auto object = [&](const std::string& name) {
    auto it = index_of.find(name);
    if (it != index_of.end()) return it->second;
    int32_t id = int32_t(mesh.object_names.size());
    mesh.object_names.push_back(name);
    index_of[name] = id;
    return id;
  };
  const auto& materials = reader.GetMaterials();
  if (from == ObjectFrom::Material)
    for (const auto& m : materials) object(m.name);
  for (const auto& shape : reader.GetShapes()) {
    const auto& sm = shape.mesh;
    size_t offset = 0;
    for (size_t f = 0; f < sm.num_face_vertices.size(); ++f) {
      size_t n = sm.num_face_vertices[f];
      if (n != 3) fail(path, "face with " + std::to_string(n) + " vertices after triangulation");
      std::array<uint32_t, 3> tri{};
      for (size_t k = 0; k < 3; ++k) {
        int vi = sm.indices[offset + k].vertex_index;
        if (vi < 0 || size_t(vi) >= mesh.positions.size())
          fail(path, "face references vertex " + std::to_string(vi + 1) + ", but the file has " +
                         std::to_string(mesh.positions.size()) + " vertices");
        tri[k] = uint32_t(vi);
      }
      offset += n;
      int32_t id;
      if (from == ObjectFrom::Group) {
        id = object(shape.name.empty() ? "default" : shape.name);
      } else {
        int mid = f < sm.material_ids.size() ? sm.material_ids[f] : -1;
        id = mid >= 0 && size_t(mid) < materials.size() ? int32_t(mid) : -2;  // -2: resolved below
      }
      mesh.triangles.push_back(tri);
      mesh.object_id.push_back(id);
    }
  }
  if (from == ObjectFrom::Material) {
    int32_t def = -1;
    for (int32_t& id : mesh.object_id)
      if (id == -2) {
        if (def < 0) def = object("default");
        id = def;
      }
    // Materials declared but never used still count as objects (stable ids across views).
  }
  finalize_mesh(mesh, path, report);
  return mesh;
}

Mesh load_ply_mesh(const fs::path& path, const std::string& face_property, LoadReport& report, bool* labelled) {
  ply::PlyMesh pm;
  try {
    pm = ply::read(path);
  } catch (const ply::PlyError& e) {
    throw LoadError(e.what());
  }
  report.files.push_back(path);
  Mesh mesh;
  mesh.positions.resize(pm.positions.size());
  for (size_t v = 0; v < pm.positions.size(); ++v)
    mesh.positions[v] = {pm.positions[v][0], pm.positions[v][1], pm.positions[v][2]};
  mesh.triangles = pm.triangles;

  std::string prop = face_property;
  if (prop.empty()) {
    for (const char* c : {"object_id", "objectId", "instance", "instance_id", "label", "segment_id", "material_index"})
      if (pm.face_properties.count(c)) {
        prop = c;
        break;
      }
  } else if (!pm.face_properties.count(prop)) {
    std::string have;
    for (auto& [n, v] : pm.face_properties) have += (have.empty() ? "" : ", ") + n;
    fail(path, "face property '" + prop + "' not found (face properties: " + (have.empty() ? "none" : have) + ")");
  }
  if (labelled) *labelled = !prop.empty();
  if (prop.empty()) {
    mesh.object_names = {"scene"};
    mesh.object_id.assign(mesh.triangles.size(), 0);
    if (!labelled) report.warn(path.string() + ": no per-face object id property; the whole mesh is object 0");
  } else {
    const auto& vals = pm.face_properties.at(prop);
    constexpr double kMaxId = 65535;
    int64_t max_id = -1;
    bool any_negative = false;
    for (double v : vals) {
      if (!std::isfinite(v) || v != std::floor(v) || v > kMaxId)
        fail(path, "face property '" + prop + "' holds " + std::to_string(v) + ": object ids out of range (integers up to " +
                       std::to_string(int(kMaxId)) + ")");
      if (v < 0) any_negative = true;
      else max_id = std::max<int64_t>(max_id, int64_t(v));
    }
    for (int64_t k = 0; k <= max_id; ++k) mesh.object_names.push_back("object_" + std::to_string(k));
    int32_t unlabeled = int32_t(max_id + 1);
    if (any_negative) mesh.object_names.push_back("unlabeled");
    mesh.object_id.resize(mesh.triangles.size());
    for (size_t t = 0; t < mesh.triangles.size(); ++t) {
      double v = vals[pm.triangle_face[t]];
      mesh.object_id[t] = v < 0 ? unlabeled : int32_t(v);
    }
  }
  finalize_mesh(mesh, path, report);
  return mesh;
}

void finalize_mesh(Mesh& mesh, const fs::path& file, LoadReport& report) {
  if (mesh.triangles.empty()) fail(file, "empty mesh (no faces)");
  for (size_t v = 0; v < mesh.positions.size(); ++v)
    if (!is_finite(mesh.positions[v])) fail(file, "vertex " + std::to_string(v) + " has a non-finite coordinate");
  if (mesh.object_id.size() != mesh.triangles.size()) fail(file, "per-face object ids do not match the faces");
  size_t kept = 0, dropped = 0;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    auto tri = mesh.triangles[t];
    for (uint32_t i : tri)
      if (i >= mesh.positions.size())
        fail(file, "triangle " + std::to_string(t) + " references vertex " + std::to_string(i) + ", but the mesh has " +
                       std::to_string(mesh.positions.size()) + " vertices");
    int32_t o = mesh.object_id[t];
    if (o < 0 || size_t(o) >= mesh.num_objects())
      fail(file, "triangle " + std::to_string(t) + " has object id " + std::to_string(o) + ", out of range [0, " +
                     std::to_string(mesh.num_objects()) + ")");
    Vec3f a = mesh.positions[tri[0]], b = mesh.positions[tri[1]], c = mesh.positions[tri[2]];
    Vec3f ab = b - a, ac = c - a;
    float lab = length(ab), lac = length(ac), lbc = length(c - b);
    bool degenerate = tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] || lab == 0 || lac == 0 || lbc == 0 ||
                      length(cross(ab, ac)) <= 1e-7f * lab * lac;
    if (degenerate) {
      ++dropped;
      continue;
    }
    mesh.triangles[kept] = tri;
    mesh.object_id[kept] = o;
    ++kept;
  }
  mesh.triangles.resize(kept);
  mesh.object_id.resize(kept);
  if (dropped) {
    report.degenerate_triangles += dropped;
    report.warn(file.string() + ": dropped " + std::to_string(dropped) + " degenerate triangles");
  }
  if (kept == 0) fail(file, "empty mesh (all " + std::to_string(dropped) + " triangles are degenerate)");
}

}  // namespace iif::scene
