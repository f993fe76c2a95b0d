#include "export/gltf_writer.h"

#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include <cmath>
#include <cstring>

#include "fusion/analytic_field_test_util.h"

namespace iif {
namespace {

using testing_util::AnalyticField;

struct Loaded {
  tinygltf::Model model;
  std::string err, warn;
  bool ok = false;
};

Loaded load(const std::vector<unsigned char>& glb) {
  Loaded l;
  tinygltf::TinyGLTF loader;
  l.ok = loader.LoadBinaryFromMemory(&l.model, &l.err, &l.warn, glb.data(), unsigned(glb.size()));
  return l;
}

template <class T>
std::vector<T> accessor_data(const tinygltf::Model& m, int index) {
  const tinygltf::Accessor& a = m.accessors[index];
  const tinygltf::BufferView& v = m.bufferViews[a.bufferView];
  const auto& buf = m.buffers[v.buffer].data;
  size_t comps = tinygltf::GetNumComponentsInType(a.type);
  std::vector<T> out(a.count * comps);
  std::memcpy(out.data(), buf.data() + v.byteOffset + a.byteOffset, out.size() * sizeof(T));
  return out;
}

float srgb_to_linear(float s) { return s <= 0.04045f ? s / 12.92f : std::pow((s + 0.055f) / 1.055f, 2.4f); }

class GltfRoundTrip : public ::testing::Test {
 protected:
  void SetUp() override {
    mesh = testing_util::two_squares();
    emitters.triangles = {3};
    emitters.radiance = {Vec3f(4.0f, 2.0f, 1.0f)};
    GltfOptions o;
    o.atlas.texel_budget = 1 << 14;
    glb = write_glb(mesh, field, emitters, o, &stats);
    loaded = load(glb);
  }
  Mesh mesh;
  AnalyticField field;
  Emitters emitters;
  GltfStats stats;
  std::vector<unsigned char> glb;
  Loaded loaded;
};

TEST_F(GltfRoundTrip, ParsesAsGltf2WithOnePrimitivePerObject) {
  ASSERT_TRUE(loaded.ok) << loaded.err;
  EXPECT_TRUE(loaded.err.empty()) << loaded.err;
  EXPECT_TRUE(loaded.warn.empty()) << loaded.warn;
  const auto& m = loaded.model;
  EXPECT_EQ(m.asset.version, "2.0");
  ASSERT_EQ(m.meshes.size(), 1u);
  ASSERT_EQ(m.meshes[0].primitives.size(), 2u);
  ASSERT_EQ(m.materials.size(), 2u);
  EXPECT_EQ(m.materials[0].name, "floor");
  EXPECT_EQ(m.materials[1].name, "plate");
  EXPECT_EQ(stats.bytes, glb.size());
  // GLB magic and version 2 in the header.
  ASSERT_GE(glb.size(), 12u);
  EXPECT_EQ(std::memcmp(glb.data(), "glTF", 4), 0);
  EXPECT_EQ(glb[4], 2);
}

TEST_F(GltfRoundTrip, PositionsAndNormalsSurvive) {
  const auto& m = loaded.model;
  ASSERT_TRUE(loaded.ok);
  for (int o = 0; o < 2; ++o) {
    const auto& prim = m.meshes[0].primitives[o];
    auto pos = accessor_data<float>(m, prim.attributes.at("POSITION"));
    auto nrm = accessor_data<float>(m, prim.attributes.at("NORMAL"));
    ASSERT_EQ(pos.size(), 2u * 3 * 3);  // two triangles, unshared vertices
    for (int t = 0; t < 2; ++t)
      for (int k = 0; k < 3; ++k) {
        Vec3f want = mesh.positions[mesh.triangles[o * 2 + t][k]];
        for (int c = 0; c < 3; ++c) EXPECT_FLOAT_EQ(pos[(t * 3 + k) * 3 + c], want[c]);
        EXPECT_FLOAT_EQ(nrm[(t * 3 + k) * 3 + 2], 1.0f);
      }
    EXPECT_EQ(m.accessors[prim.attributes.at("POSITION")].minValues.size(), 3u);
  }
}

TEST_F(GltfRoundTrip, TexturesHoldTheBakedMaterial) {
  const auto& m = loaded.model;
  ASSERT_TRUE(loaded.ok);
  const auto& mat = m.materials[1];
  const auto& base = m.images[m.textures[mat.pbrMetallicRoughness.baseColorTexture.index].source];
  const auto& mr = m.images[m.textures[mat.pbrMetallicRoughness.metallicRoughnessTexture.index].source];
  ASSERT_GT(base.width, 0);
  ASSERT_EQ(base.image.size(), size_t(base.width) * base.height * base.component);
  // Look up the centroid of every triangle through its UVs, compare with the analytic field.
  for (int o = 0; o < 2; ++o) {
    const auto& prim = m.meshes[0].primitives[o];
    auto uv = accessor_data<float>(m, prim.attributes.at("TEXCOORD_0"));
    auto pos = accessor_data<float>(m, prim.attributes.at("POSITION"));
    for (int t = 0; t < 2; ++t) {
      float u = 0, v = 0;
      Vec3f c(0.0f);
      for (int k = 0; k < 3; ++k) {
        u += uv[(t * 3 + k) * 2] / 3;
        v += uv[(t * 3 + k) * 2 + 1] / 3;
        c += Vec3f(pos[(t * 3 + k) * 3], pos[(t * 3 + k) * 3 + 1], pos[(t * 3 + k) * 3 + 2]) / 3.0f;
      }
      int x = int(u * base.width), y = int(v * base.height);
      MaterialSample want = AnalyticField::eval(c, o);
      const unsigned char* px = &base.image[(size_t(y) * base.width + x) * base.component];
      // One texel is 1/size of the triangle, so the field changes by <= 1/16 across it.
      for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(srgb_to_linear(px[ch] / 255.0f), want.albedo[ch], 0.05f);
      const unsigned char* q = &mr.image[(size_t(y) * mr.width + x) * mr.component];
      EXPECT_NEAR(q[1] / 255.0f, want.roughness, 1.0f / 255);
      EXPECT_NEAR(q[2] / 255.0f, want.metallic, 1.0f / 255);
    }
  }
}

TEST_F(GltfRoundTrip, EmitterBecomesEmissiveTextureWithStrength) {
  const auto& m = loaded.model;
  ASSERT_TRUE(loaded.ok);
  EXPECT_EQ(m.materials[0].emissiveTexture.index, -1);
  const auto& mat = m.materials[1];
  ASSERT_GE(mat.emissiveTexture.index, 0);
  ASSERT_TRUE(mat.extensions.count("KHR_materials_emissive_strength"));
  EXPECT_DOUBLE_EQ(mat.extensions.at("KHR_materials_emissive_strength").Get("emissiveStrength").GetNumberAsDouble(), 4.0);
  ASSERT_EQ(m.extensionsUsed.size(), 1u);
  // Inside triangle 3 (second triangle of the plate) the texture is Le / 4 = (1, 0.5, 0.25).
  const auto& img = m.images[m.textures[mat.emissiveTexture.index].source];
  const auto& prim = m.meshes[0].primitives[1];
  auto uv = accessor_data<float>(m, prim.attributes.at("TEXCOORD_0"));
  float u = (uv[6] + uv[8] + uv[10]) / 3, v = (uv[7] + uv[9] + uv[11]) / 3;
  const unsigned char* px = &img.image[(size_t(v * img.height) * img.width + size_t(u * img.width)) * img.component];
  EXPECT_NEAR(srgb_to_linear(px[0] / 255.0f), 1.0f, 0.01f);
  EXPECT_NEAR(srgb_to_linear(px[1] / 255.0f), 0.5f, 0.01f);
  EXPECT_NEAR(srgb_to_linear(px[2] / 255.0f), 0.25f, 0.01f);
  // The first plate triangle does not emit.
  float u0 = (uv[0] + uv[2] + uv[4]) / 3, v0 = (uv[1] + uv[3] + uv[5]) / 3;
  EXPECT_EQ(img.image[(size_t(v0 * img.height) * img.width + size_t(u0 * img.width)) * img.component], 0);
}

TEST(GltfWriter, EmptyMeshThrows) {
  AnalyticField f;
  EXPECT_THROW(write_glb(Mesh{}, f, Emitters{}), std::invalid_argument);
}

TEST(GltfWriter, SrgbEncodingMatchesTheStandard) {
  EXPECT_FLOAT_EQ(linear_to_srgb(0.0f), 0.0f);
  EXPECT_NEAR(linear_to_srgb(1.0f), 1.0f, 1e-6f);
  EXPECT_NEAR(linear_to_srgb(0.18f), 0.4613561f, 1e-5f);
  EXPECT_NEAR(linear_to_srgb(0.002f), 0.02584f, 1e-6f);
}

}  // namespace
}  // namespace iif
