/* example.albedo_tint: multiply the albedo of a MaterialField by an RGB factor.

An example plugin node that reads and returns domain values: it is built with the SDK's domain
component (docs/plugins.md, "The domain component"). Its output is a MaterialField of its own
kind, "example.tinted", which the engine's disk cache stores and loads like any built-in field.

Inputs:
  field (MaterialField): the materials to tint.
  scene (Scene): read for the metrics only.
Outputs:
  field (MaterialField): kind "example.tinted": the input's albedo * factor, clamped to [0, 1];
                         roughness, metallic and the scale heads as the input's.
Parameters:
  factor (json, default [1, 1, 1]): the RGB multiplier, three numbers >= 0.
Metrics:
  albedo_{before,after}_{r,g,b}: the mean albedo of the input and of the output field on the
  surface seen through a 16 x 16 grid of pixel centres of view 0; hits: how many of those rays
  hit the mesh.
*/
#include <iif/node.h>
#include <iif/serialize.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "example_nodes.h"
#include "fusion/material_field.h"
#include "scene/scene.h"

namespace {

// A MaterialField that wraps another one: queries it, then multiplies the albedo.
class TintedField final : public iif::MaterialField {
 public:
  static constexpr const char* kKind = "example.tinted";  // prefixed with the plugin's name
  TintedField(std::shared_ptr<const iif::MaterialField> base, iif::Vec3f factor)
      : base_(std::move(base)), factor_(factor) {}

  void query(int view, const iif::Vec3f* points, const int32_t* objects, size_t n,
             iif::MaterialSample* out) const override {
    base_->query(view, points, objects, n, out);
    for (size_t i = 0; i < n; ++i) {
      const iif::Vec3f a = out[i].albedo * factor_;
      out[i].albedo = {iif::clamp01(a.x), iif::clamp01(a.y), iif::clamp01(a.z)};
    }
  }
  std::string kind() const override { return kKind; }

  // The kind first (MaterialField::deserialize dispatches on it), then what load() reads back.
  void serialize(iif::Writer& w) const override {
    w.str(kKind);
    base_->serialize(w);
    w.pod(factor_);
  }
  static std::shared_ptr<const iif::MaterialField> load(iif::Reader& r) {  // after the kind
    auto base = iif::MaterialField::deserialize(r);
    const auto factor = r.pod<iif::Vec3f>();
    return std::make_shared<TintedField>(std::move(base), factor);
  }

 protected:
  // The default hashes the serialised bytes, which would serialise the whole base field again;
  // its content hash (computed once, kept by the value) and the factor say the same.
  iif::Hash128 compute_hash() const override {
    return iif::Hasher().str(kKind).hash(base_->content_hash()).pod(factor_).finish();
  }

 private:
  std::shared_ptr<const iif::MaterialField> base_;
  iif::Vec3f factor_;
};

// The distance along r to the first triangle of mesh it hits (Moller-Trumbore), and that
// triangle. Brute force: enough for the 256 rays of the metrics.
std::optional<std::pair<float, size_t>> first_hit(const iif::Mesh& mesh, const iif::Ray& r) {
  std::optional<std::pair<float, size_t>> best;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    const iif::Vec3f p0 = mesh.positions[tri[0]];
    const iif::Vec3f e1 = mesh.positions[tri[1]] - p0, e2 = mesh.positions[tri[2]] - p0;
    const iif::Vec3f p = iif::cross(r.dir, e2);
    const float det = iif::dot(e1, p);
    if (std::abs(det) < 1e-12f) continue;
    const iif::Vec3f s = r.origin - p0;
    const float u = iif::dot(s, p) / det;
    const iif::Vec3f q = iif::cross(s, e1);
    const float v = iif::dot(r.dir, q) / det;
    const float d = iif::dot(e2, q) / det;
    if (u < 0 || v < 0 || u + v > 1 || d <= 1e-6f) continue;
    if (!best || d < best->first) best = {{d, t}};
  }
  return best;
}

// The surface points (with their object ids) seen through a 16 x 16 grid of view 0's pixels.
void view0_points(const iif::Scene& scene, std::vector<iif::Vec3f>& points, std::vector<int32_t>& objects) {
  if (scene.views.empty()) return;
  const iif::Camera& cam = scene.views[0].camera;
  for (int j = 0; j < 16; ++j)
    for (int i = 0; i < 16; ++i) {
      const iif::Ray ray = cam.ray((i + 0.5f) * cam.width / 16, (j + 0.5f) * cam.height / 16);
      if (auto hit = first_hit(scene.mesh, ray)) {
        points.push_back(ray.origin + ray.dir * hit->first);
        objects.push_back(scene.mesh.object_id.empty() ? -1 : scene.mesh.object_id[hit->second]);
      }
    }
}

// The mean albedo of field at the points, queried as view 0 sees them.
iif::Vec3f mean_albedo(const iif::MaterialField& field, const std::vector<iif::Vec3f>& points,
                       const std::vector<int32_t>& objects) {
  std::vector<iif::MaterialSample> samples(points.size());
  if (!points.empty()) field.query(0, points.data(), objects.data(), points.size(), samples.data());
  iif::Vec3f sum(0.0f);
  for (const auto& s : samples) sum += s.albedo;
  return points.empty() ? sum : sum / float(points.size());
}

iif::NodeDef make_albedo_tint_node() {
  iif::NodeSchema schema("example.albedo_tint", 1, "Multiplies a MaterialField's albedo by an RGB factor (an example plugin).");
  schema.input("field", "MaterialField", "the materials to tint")
      .input("scene", "Scene", "read for the metrics: the surface view 0 sees")
      .output("field", "MaterialField", "kind example.tinted: albedo * factor, clamped to [0, 1]")
      .param_json("factor", nlohmann::json::array({1, 1, 1}), "RGB multiplier, three numbers >= 0");
  auto run = [](iif::NodeContext& ctx) {
    const nlohmann::json& f = ctx.params().at("factor");  // param_json: the node checks the shape
    if (!f.is_array() || f.size() != 3 || !std::all_of(f.begin(), f.end(), [](const auto& x) {
          return x.is_number() && x.template get<double>() >= 0;
        }))
      throw iif::NodeError("parameter 'factor' = " + f.dump() + ": expected three numbers >= 0");
    const iif::Vec3f factor(f[0].get<float>(), f[1].get<float>(), f[2].get<float>());
    auto field = ctx.require<iif::MaterialField>("field");
    auto scene = ctx.require<iif::Scene>("scene");
    auto tinted = std::make_shared<TintedField>(field, factor);

    std::vector<iif::Vec3f> points;
    std::vector<int32_t> objects;
    view0_points(*scene, points, objects);
    const iif::Vec3f before = mean_albedo(*field, points, objects), after = mean_albedo(*tinted, points, objects);
    ctx.metric("hits", double(points.size()));
    const char* channel[3] = {"r", "g", "b"};
    for (int c = 0; c < 3; ++c) {
      ctx.metric(std::string("albedo_before_") + channel[c], before[c]);
      ctx.metric(std::string("albedo_after_") + channel[c], after[c]);
    }
    ctx.output("field", std::move(tinted));
  };
  return {std::move(schema), run};
}

}  // namespace

void example::add_albedo_tint_node(iif::Registry& registry) {
  // The loader of the kind: registered here, from the entry point, not by a static initialiser,
  // so that a plugin the host refuses before calling it registers no code the host then unloads.
  iif::MaterialField::register_kind(TintedField::kKind, &TintedField::load);
  registry.add_node(make_albedo_tint_node());
}
