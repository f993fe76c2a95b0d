#include "export/gltf_writer.h"

#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>

#include "core/image_io.h"
#include "fusion/atlas_bake.h"

namespace iif {

float linear_to_srgb(float x) {
  x = clamp01(std::isfinite(x) ? x : 0.0f);
  return x <= 0.0031308f ? 12.92f * x : 1.055f * std::pow(x, 1.0f / 2.4f) - 0.055f;
}

namespace {

struct BinaryBuffer {
  std::vector<unsigned char> data;
  // Appends bytes as a new buffer view (4-byte aligned, as accessors require); returns its index.
  int append(tinygltf::Model& model, const void* bytes, size_t size, int target) {
    while (data.size() % 4) data.push_back(0);
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = data.size();
    view.byteLength = size;
    if (target) view.target = target;
    const auto* p = static_cast<const unsigned char*>(bytes);
    data.insert(data.end(), p, p + size);
    model.bufferViews.push_back(view);
    return int(model.bufferViews.size() - 1);
  }
};

int add_accessor(tinygltf::Model& model, int view, size_t count, int type, std::vector<double> mn = {},
                 std::vector<double> mx = {}) {
  tinygltf::Accessor a;
  a.bufferView = view;
  a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
  a.count = count;
  a.type = type;
  a.minValues = std::move(mn);
  a.maxValues = std::move(mx);
  model.accessors.push_back(a);
  return int(model.accessors.size() - 1);
}

int add_png_texture(tinygltf::Model& model, BinaryBuffer& bin, const ImageU8& image, const std::string& name) {
  std::vector<unsigned char> png = encode_png_u8(image);
  tinygltf::Image img;
  img.name = name;
  img.mimeType = "image/png";
  img.bufferView = bin.append(model, png.data(), png.size(), 0);
  model.images.push_back(img);
  tinygltf::Texture tex;
  tex.name = name;
  tex.source = int(model.images.size() - 1);
  tex.sampler = 0;
  model.textures.push_back(tex);
  return int(model.textures.size() - 1);
}

Vec3f to_output_frame(const Vec3f& p, bool z_up) { return z_up ? Vec3f(p.x, p.z, -p.y) : p; }

}  // namespace

std::vector<unsigned char> write_glb(const Mesh& mesh, const MaterialField& field, const Emitters& emitters,
                                     const GltfOptions& options, GltfStats* stats) {
  if (mesh.triangles.empty()) throw std::invalid_argument("glTF export: the mesh has no triangles");
  const size_t ntri = mesh.triangles.size();
  TriangleAtlas atlas = pack_triangle_atlas(mesh, options.atlas);

  // Per-triangle emission (double-sided constant radiance, as the path tracer treats it).
  std::vector<Vec3f> emission(ntri, Vec3f(0.0f));
  float max_emission = 0;
  for (size_t e = 0; e < emitters.triangles.size(); ++e) {
    uint32_t t = emitters.triangles[e];
    if (t >= ntri) throw std::invalid_argument("glTF export: emitter triangle " + std::to_string(t) + " out of range");
    emission[t] = vmax(emitters.radiance[e], Vec3f(0.0f));
    max_emission = std::max(max_emission, max_component(emission[t]));
  }

  // Bake: every texel of every tile is one query point (fusion/atlas_bake.h).
  AtlasBake baked = bake_atlas(mesh, atlas, field);
  ImageU8 base(atlas.width, atlas.height, 4, 255), mr(atlas.width, atlas.height, 3, 255),
      emis(atlas.width, atlas.height, 3, 0);
  for (size_t t = 0; t < ntri; ++t) {
    const AtlasTile& tile = atlas.tiles[t];
    bool emits = max_component(emission[t]) > 0 && max_emission > 0;
    for (int j = 0; j < tile.size; ++j)
      for (int i = 0; i < tile.size; ++i) {
        const MaterialSample& s = baked.texels[baked.tile_offset[t] + size_t(j) * tile.size + i];
        int x = tile.x + i, y = tile.y + j;
        for (int c = 0; c < 3; ++c) base.at(x, y, c) = quantize8(linear_to_srgb(s.albedo[c]));
        mr.at(x, y, 1) = quantize8(s.roughness);
        mr.at(x, y, 2) = quantize8(s.metallic);
        if (emits)
          for (int c = 0; c < 3; ++c) emis.at(x, y, c) = quantize8(linear_to_srgb(emission[t][c] / max_emission));
      }
  }

  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = options.generator;
  BinaryBuffer bin;
  tinygltf::Sampler sampler;
  sampler.magFilter = TINYGLTF_TEXTURE_FILTER_LINEAR;
  sampler.minFilter = TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_LINEAR;
  sampler.wrapS = sampler.wrapT = TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE;
  model.samplers.push_back(sampler);
  int base_tex = add_png_texture(model, bin, base, "base_color");
  int mr_tex = add_png_texture(model, bin, mr, "metallic_roughness");
  int emis_tex = max_emission > 0 ? add_png_texture(model, bin, emis, "emission") : -1;

  // Group triangles by object; one primitive + material per object that has triangles.
  size_t nobj = std::max<size_t>(mesh.num_objects(), 1);
  std::vector<std::vector<uint32_t>> by_object(nobj);
  for (size_t t = 0; t < ntri; ++t) {
    int32_t o = mesh.object_id.empty() ? 0 : mesh.object_id[t];
    by_object[size_t(std::clamp<int32_t>(o, 0, int32_t(nobj) - 1))].push_back(uint32_t(t));
  }
  tinygltf::Mesh gmesh;
  gmesh.name = "scene";
  GltfStats st;
  for (size_t o = 0; o < nobj; ++o) {
    if (by_object[o].empty()) continue;
    std::vector<float> pos, nrm, uv;
    std::vector<double> mn(3, 1e30), mx(3, -1e30);
    bool object_emits = false;
    for (uint32_t t : by_object[o]) {
      const auto& tri = mesh.triangles[t];
      Vec3f p[3];
      for (int k = 0; k < 3; ++k) p[k] = to_output_frame(mesh.positions[tri[k]], options.z_up);
      Vec3f n = normalize(cross(p[1] - p[0], p[2] - p[0]));
      Vec2f tuv[3];
      tile_corner_uvs(atlas, atlas.tiles[t], tuv);
      for (int k = 0; k < 3; ++k) {
        for (int c = 0; c < 3; ++c) {
          pos.push_back(p[k][c]);
          nrm.push_back(n[c]);
          mn[c] = std::min(mn[c], double(p[k][c]));
          mx[c] = std::max(mx[c], double(p[k][c]));
        }
        uv.push_back(tuv[k].x);
        uv.push_back(tuv[k].y);
      }
      object_emits |= max_component(emission[t]) > 0;
    }
    size_t nvert = pos.size() / 3;
    tinygltf::Primitive prim;
    prim.mode = TINYGLTF_MODE_TRIANGLES;
    prim.attributes["POSITION"] =
        add_accessor(model, bin.append(model, pos.data(), pos.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER), nvert,
                     TINYGLTF_TYPE_VEC3, mn, mx);
    prim.attributes["NORMAL"] = add_accessor(
        model, bin.append(model, nrm.data(), nrm.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER), nvert, TINYGLTF_TYPE_VEC3);
    prim.attributes["TEXCOORD_0"] = add_accessor(
        model, bin.append(model, uv.data(), uv.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER), nvert, TINYGLTF_TYPE_VEC2);

    tinygltf::Material mat;
    if (o < mesh.object_names.size()) {
      mat.name = mesh.object_names[o];
    } else {
      mat.name = "object_";  // (appended, not "a" + to_string: GCC 12 -Wrestrict false positive)
      mat.name += std::to_string(o);
    }
    mat.doubleSided = true;  // indoor meshes are often single-sheet walls seen from inside
    mat.pbrMetallicRoughness.baseColorTexture.index = base_tex;
    mat.pbrMetallicRoughness.metallicRoughnessTexture.index = mr_tex;
    mat.pbrMetallicRoughness.metallicFactor = 1.0;   // factors multiply the textures
    mat.pbrMetallicRoughness.roughnessFactor = 1.0;
    if (object_emits && emis_tex >= 0) {
      mat.emissiveTexture.index = emis_tex;
      double strength = std::max(1.0f, max_emission);
      double factor = std::min(1.0f, max_emission);
      mat.emissiveFactor = {factor, factor, factor};
      if (strength > 1.0) {
        tinygltf::Value::Object ext;
        ext["emissiveStrength"] = tinygltf::Value(strength);
        mat.extensions["KHR_materials_emissive_strength"] = tinygltf::Value(ext);
      }
      ++st.emissive_materials;
    }
    model.materials.push_back(mat);
    prim.material = int(model.materials.size() - 1);
    gmesh.primitives.push_back(prim);
  }
  if (st.emissive_materials && max_emission > 1.0f) model.extensionsUsed.push_back("KHR_materials_emissive_strength");
  model.meshes.push_back(gmesh);
  tinygltf::Node node;
  node.name = "scene";
  node.mesh = 0;
  model.nodes.push_back(node);
  tinygltf::Scene scene;
  scene.name = "iif reconstruction";
  scene.nodes.push_back(0);
  model.scenes.push_back(scene);
  model.defaultScene = 0;

  while (bin.data.size() % 4) bin.data.push_back(0);
  tinygltf::Buffer buffer;
  buffer.data = std::move(bin.data);
  model.buffers.push_back(std::move(buffer));

  std::ostringstream out;
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToStream(&model, out, false, true)) throw std::runtime_error("glTF export: tinygltf failed to write");
  std::string s = out.str();
  st.atlas_width = atlas.width;
  st.atlas_height = atlas.height;
  st.primitives = gmesh.primitives.size();
  st.bytes = s.size();
  if (stats) *stats = st;
  return std::vector<unsigned char>(s.begin(), s.end());
}

}  // namespace iif
