// The reconstructed scene as glTF 2.0 binary (.glb), written with tinygltf.
//
// Layout: one mesh with one primitive per object (named after the object), each with its own
// metallic-roughness material; all materials share three textures baked into one triangle
// atlas (fusion/triangle_atlas.h):
//   baseColorTexture          albedo, sRGB-encoded 8-bit (glTF requires sRGB for colour maps)
//   metallicRoughnessTexture  G = roughness, B = metallic, linear 8-bit (R unused, 255)
//   emissiveTexture           emitter radiance / max radiance, sRGB-encoded, on emitting objects,
//                             with emissiveFactor 1 and KHR_materials_emissive_strength = max
//                             radiance when it exceeds 1 (core glTF clamps emission to [0, 1]).
// Vertices are not shared between triangles (each triangle owns its atlas tile); normals are
// flat. Scene units are kept as they are; `z_up` rotates a z-up scene into glTF's y-up frame.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "fusion/material_field.h"
#include "fusion/triangle_atlas.h"
#include "render/path_tracer.h"
#include "scene/scene.h"

namespace iif {

struct GltfOptions {
  AtlasOptions atlas;
  bool z_up = false;
  std::string generator = "iif";
};

struct GltfStats {
  int atlas_width = 0, atlas_height = 0;
  size_t primitives = 0, emissive_materials = 0;
  size_t bytes = 0;
};

// Bakes `field` (queried with view = -1 at each texel's surface point) and the per-triangle
// emission of `emitters` into textures and returns the .glb bytes. Throws on an empty mesh.
std::vector<unsigned char> write_glb(const Mesh& mesh, const MaterialField& field, const Emitters& emitters,
                                     const GltfOptions& options = {}, GltfStats* stats = nullptr);

// sRGB transfer function (IEC 61966-2-1), linear -> encoded, for the colour textures.
float linear_to_srgb(float linear);

}  // namespace iif
