// A small, strict PLY reader and writer (ASCII, binary little- and big-endian).
//
// Why not a library: Debian 12 packages no PLY library that exposes custom face properties
// (tinyply and happly are not packaged; assimp drops every face property except material_index),
// and the per-face `object_id` / `label` property is the whole point for us. The format is small;
// this reader checks everything it reads and names the file in every error.
//
// Reads: element `vertex` (float/double/int properties x, y, z; others ignored), element `face`
// (list property `vertex_indices` or `vertex_index`; polygons are fan-triangulated; every scalar
// face property is kept), any other element is read past. Writes triangle meshes with optional
// integer face properties.
#pragma once
#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace iif::ply {

struct PlyError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

enum class Format { Ascii, BinaryLittleEndian, BinaryBigEndian };

struct PlyMesh {
  Format format = Format::Ascii;
  std::vector<std::array<float, 3>> positions;
  std::vector<std::array<uint32_t, 3>> triangles;  // fan-triangulated faces
  std::vector<uint32_t> triangle_face;             // source face of each triangle
  size_t face_count = 0;                           // faces in the file
  std::map<std::string, std::vector<double>> face_properties;  // scalar face properties, per face
};

PlyMesh read(const std::filesystem::path& path);
// `name` appears in error messages.
PlyMesh decode(const unsigned char* data, size_t size, const std::string& name);

// Writes a triangle mesh; `face_int_properties` become `property int <name>` on the face element.
void write(const std::filesystem::path& path, Format format, const std::vector<std::array<float, 3>>& positions,
           const std::vector<std::array<uint32_t, 3>>& triangles,
           const std::map<std::string, std::vector<int32_t>>& face_int_properties = {});

}  // namespace iif::ply
