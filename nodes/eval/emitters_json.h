// Emitters as JSON: the `emitters` array of export.json's reconstruction.json and of a scene's
// truth/emitters.json (docs/file-formats.md), one entry per emitting triangle,
// {"triangle": id, "radiance": [r, g, b]} (other members such as object, area and power are
// ignored on reading).
#pragma once
#include <filesystem>

#include "render/path_tracer.h"
#include "scene/scene.h"

namespace iif {

// Reads `path`'s emitters against `mesh`. Throws std::invalid_argument naming the file and the
// JSON path of a malformed entry, or a triangle outside the mesh.
Emitters read_emitters_json(const std::filesystem::path& path, const Mesh& mesh);

}  // namespace iif
