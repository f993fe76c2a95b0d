// export.json — the reconstruction as one JSON file (schema: docs/export.md, export/export_json.h)
// -----------------------------------------------------------------------------------------------
// Per object: area-weighted mean albedo / roughness / metallic of the final field and, when the
// field is the parameter fit's (kind "per_object_fit"), its affine transforms; the emitters with
// radiance, area and power; the camera response as a 3 x N table; and every metric handed in.
// Writes `<name>` (default reconstruction.json) into the run's output folder.
#include "export/export_json.h"
#include "iif/param_binding.h"
#include "iif/registry.h"
#include "iif/values.h"
#include "ipt/per_object_field.h"
#include "ipt/values.h"

namespace iif {
namespace {

nlohmann::json object_transforms(const MaterialField& field) {
  auto* fit = dynamic_cast<const ipt::PerObjectFitField*>(&field);
  if (!fit) return nullptr;
  nlohmann::json arr = nlohmann::json::array();
  for (size_t o = 0; o < fit->objects(); ++o) {
    const double* t = fit->transform(o);
    arr.push_back({{"albedo_affine", {{t[0], t[1], t[2], t[9]}, {t[3], t[4], t[5], t[10]}, {t[6], t[7], t[8], t[11]}}},
                   {"roughness_affine", {t[12], t[13]}},
                   {"metallic_affine", {t[14], t[15]}}});
  }
  return arr;
}

// The node's parameters; the sample count's default is the document builder's.
struct ExportJsonOptions {
  std::string name = "reconstruction.json";
  int samples = ExportJsonInputs{}.samples;
};

// Each parameter once (iif/param_binding.h): its default is the field's.
const ParamBinder<ExportJsonOptions>& export_json_params() {
  using O = ExportJsonOptions;
  static const auto params = ParamBinder<O>()
                                 .param_string("name", &O::name, "file name in the output folder")
                                 .param_int("samples", &O::samples, 16, 1 << 24, "surface points for the per-object means");
  return params;
}

NodeDef make_export_json() {
  NodeSchema s("export.json", 1, "per-object parameters, emitters, CRF and metrics as one JSON file");
  s.input("scene", "Scene")
      .input("field", "MaterialField", "final materials")
      .optional_input("emitters", "EmitterSet")
      .optional_input("crf", "CameraResponse")
      .optional_input("metrics", "Json", "metrics to record (an object of numbers)")
      .optional_input("metrics2", "Json", "more metrics, merged")
      .output("json", "Json", "the document")
      .output("files", "FileSet", "the document as a file");
  export_json_params().declare(s);
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    const ExportJsonOptions o = export_json_params().fill(ctx);
    auto scene = ctx.require<Scene>("scene");
    auto field = ctx.require<MaterialField>("field");
    auto em = ctx.input_as<ipt::EmitterSet>("emitters");
    auto crf = ctx.input_as<ipt::CameraResponse>("crf");
    nlohmann::json metrics = nlohmann::json::object();
    for (const char* port : {"metrics", "metrics2"})
      if (auto m = ctx.input_as<Json>(port); m && m->value.is_object()) metrics.update(m->value);
    CrfTable table;
    if (crf && scene->ldr) table = crf->table(1024);
    ExportJsonInputs in;
    in.mesh = &scene->mesh;
    in.field = field.get();
    in.emitters = em ? &em->emitters : nullptr;
    in.crf = table.empty() ? nullptr : &table;
    in.object_parameters = object_transforms(*field);
    in.metrics = metrics;
    in.samples = o.samples;
    nlohmann::json doc = make_export_json(in);
    validate_export_json(doc);
    std::string text = doc.dump(1);
    ctx.output("files", std::make_shared<FileSet>(std::vector<FileSet::File>{
                            {o.name, std::vector<unsigned char>(text.begin(), text.end())}}));
    ctx.output("json", std::make_shared<Json>(std::move(doc)));
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_export_json);
}  // namespace iif
