/* example.emitter_power: the power of each emitting object, and the emitters of the strongest.

An example plugin node that reads and returns an EmitterSet (docs/plugins.md, "The domain
component"), for the lighting ablation "how much do the weaker emitters matter?": `power` says
how the emitted power splits over the scene's objects, and `emitters` keeps only the `keep`
strongest emitting objects, for the built-in nodes downstream (the transport cache, the
relighting, the export) to run with.

Inputs:
  emitters (EmitterSet): the emitters (ipt.lighting's solve, relight.true_emitters, ...).
  scene (Scene): the mesh their triangles index: areas, object ids and names.
Outputs:
  power (Json): {"total": [r, g, b], "objects": [{"object", "name", "triangles", "area", "power",
                "unobserved_power", "kept"}, ...]}, one entry per emitting object, strongest
                (luminance of power) first. A triangle's power is radiance * 2 pi * area (W, a
                Lambertian emitter, both sides); unobserved_power is the part of it the lighting
                solve placed on surfaces no view sees (EmitterSet::unobserved).
  emitters (EmitterSet): the input's emitters on the kept objects, in the input's order, with
                         their unobserved entries; pruned as the input's.
Parameters:
  keep (int, default 0): how many emitting objects to keep, strongest first; 0 keeps all.
Metrics:
  objects: emitting objects; power_total: luminance of the total power (W); power_kept: the
  kept objects' share of it.
*/
#include <iif/node.h>
#include <iif/values.h>

#include <algorithm>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "example_nodes.h"
#include "ipt/values.h"
#include "scene/scene.h"

namespace {

struct ObjectPower {
  int32_t object = -1;  // -1: the mesh has no object ids
  size_t triangles = 0;
  double area = 0;
  iif::Vec3f power{0.0f}, unobserved{0.0f};
};

nlohmann::json rgb(const iif::Vec3f& c) { return {c.x, c.y, c.z}; }

// Per emitting object, strongest first (ties: lower object id first, so the order is defined).
std::vector<ObjectPower> power_per_object(const iif::Mesh& mesh, const iif::ipt::EmitterSet& set) {
  std::map<int32_t, ObjectPower> by_object;
  const iif::Emitters& e = set.emitters;
  for (size_t i = 0; i < e.triangles.size(); ++i) {
    const uint32_t t = e.triangles[i];
    if (t >= mesh.triangles.size())
      throw iif::NodeError("the emitters name triangle " + std::to_string(t) + ", the scene has " +
                           std::to_string(mesh.triangles.size()) + ": not the scene they were solved for");
    const int32_t o = mesh.object_id.empty() ? -1 : mesh.object_id[t];
    ObjectPower& p = by_object[o];
    p.object = o;
    p.triangles += 1;
    const float area = iif::triangle_area(mesh, t);
    p.area += area;
    p.power += e.radiance[i] * (2.0f * iif::kPi * area);
  }
  for (const auto& u : set.unobserved)  // its triangles are among e's already
    if (auto it = by_object.find(u.object); it != by_object.end()) it->second.unobserved += u.power();
  std::vector<ObjectPower> out;
  for (const auto& [o, p] : by_object) out.push_back(p);
  std::stable_sort(out.begin(), out.end(), [](const ObjectPower& a, const ObjectPower& b) {
    return iif::luminance(a.power) > iif::luminance(b.power);
  });
  return out;
}

iif::NodeDef make_emitter_power_node() {
  iif::NodeSchema schema("example.emitter_power", 1,
                         "Power per emitting object, and the emitters of the `keep` strongest (an example plugin).");
  schema.input("emitters", "EmitterSet", "the emitters to measure")
      .input("scene", "Scene", "the mesh the emitters' triangles index")
      .output("power", "Json", "per emitting object, strongest first: triangles, area, power [W, rgb], kept")
      .output("emitters", "EmitterSet", "the input's emitters on the kept objects only")
      .param_int("keep", 0, 0, std::nullopt, "emitting objects to keep, strongest first; 0 keeps all");
  auto run = [](iif::NodeContext& ctx) {
    auto in = ctx.require<iif::ipt::EmitterSet>("emitters");
    auto scene = ctx.require<iif::Scene>("scene");
    const std::vector<ObjectPower> objects = power_per_object(scene->mesh, *in);
    const size_t keep = size_t(ctx.param<int64_t>("keep"));
    const size_t n_kept = keep == 0 ? objects.size() : std::min(keep, objects.size());

    std::set<int32_t> kept;
    nlohmann::json rows = nlohmann::json::array();
    iif::Vec3f total(0.0f), total_kept(0.0f);
    for (size_t i = 0; i < objects.size(); ++i) {
      const ObjectPower& p = objects[i];
      const bool k = i < n_kept;
      if (k) {
        kept.insert(p.object);
        total_kept += p.power;
      }
      total += p.power;
      const auto& names = scene->mesh.object_names;
      rows.push_back({{"object", p.object},
                      {"name", p.object >= 0 && size_t(p.object) < names.size() ? names[p.object] : ""},
                      {"triangles", p.triangles},
                      {"area", p.area},
                      {"power", rgb(p.power)},
                      {"unobserved_power", rgb(p.unobserved)},
                      {"kept", k}});
    }

    auto out = std::make_shared<iif::ipt::EmitterSet>();
    out->pruned = in->pruned;
    const iif::Mesh& mesh = scene->mesh;
    for (size_t i = 0; i < in->emitters.triangles.size(); ++i) {
      const uint32_t t = in->emitters.triangles[i];
      if (kept.count(mesh.object_id.empty() ? -1 : mesh.object_id[t])) {
        out->emitters.triangles.push_back(t);
        out->emitters.radiance.push_back(in->emitters.radiance[i]);
      }
    }
    for (const auto& u : in->unobserved)
      if (kept.count(u.object)) out->unobserved.push_back(u);

    const double lum_total = iif::luminance(total);
    ctx.metric("objects", double(objects.size()));
    ctx.metric("power_total", lum_total);
    ctx.metric("power_kept", lum_total > 0 ? iif::luminance(total_kept) / lum_total : 1.0);
    ctx.output("power", std::make_shared<iif::Json>(nlohmann::json{{"total", rgb(total)}, {"objects", rows}}));
    ctx.output("emitters", std::move(out));
  };
  return {std::move(schema), run};
}

}  // namespace

void example::add_emitter_power_node(iif::Registry& registry) { registry.add_node(make_emitter_power_node()); }
