// The reconstruction as one JSON document (docs/export.md has the schema):
//
//   {
//     "format": "iif.reconstruction", "version": 1,
//     "objects":  [{"id", "name", "triangles", "area", "albedo_mean": [r,g,b],
//                   "roughness_mean", "metallic_mean", "emitting", "parameters"?}],
//     "emitters": [{"triangle", "object", "radiance": [r,g,b], "area", "power": [r,g,b]}],
//     "crf":      null | {"samples": N, "curves": [[N floats] x 3]},
//     "metrics":  {"<name>": number}
//   }
//
// Means are area-weighted over each object's surface (stratified points per triangle, a
// fixed count per unit area, at least one per triangle). "parameters" is copied from the
// parameter fit's per-object entry (the affine transforms) when one is given.
#pragma once
#include <nlohmann/json.hpp>

#include "fusion/material_field.h"
#include "render/path_tracer.h"
#include "scene/scene.h"

namespace iif {

struct ExportJsonInputs {
  const Mesh* mesh = nullptr;
  const MaterialField* field = nullptr;
  const Emitters* emitters = nullptr;         // may be null (no emitters)
  const CrfTable* crf = nullptr;              // may be null (HDR input, nothing fitted)
  nlohmann::json object_parameters;           // null, an array indexed by object, or an object keyed by name
  nlohmann::json metrics = nlohmann::json::object();
  int samples = 65536;                        // total surface points for the object means
};

nlohmann::json make_export_json(const ExportJsonInputs& in);

// Checks the document against the schema above; throws std::invalid_argument naming the JSON
// path of the first problem (e.g. "objects[3].albedo_mean: expected 3 numbers").
void validate_export_json(const nlohmann::json& doc);

}  // namespace iif
