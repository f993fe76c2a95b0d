#include "export/export_json.h"

#include <gtest/gtest.h>

#include "fusion/analytic_field_test_util.h"

namespace iif {
namespace {

using nlohmann::json;

class ExportJson : public ::testing::Test {
 protected:
  void SetUp() override {
    mesh = testing_util::two_squares();
    emitters.triangles = {2};
    emitters.radiance = {Vec3f(3.0f, 3.0f, 1.0f)};
    for (int c = 0; c < 3; ++c) crf.curve[c] = {0.0f, 0.6f, 1.0f};
    ExportJsonInputs in;
    in.mesh = &mesh;
    in.field = &field;
    in.emitters = &emitters;
    in.crf = &crf;
    in.object_parameters = json::array({json{{"albedo_affine", {1, 0, 0, 0}}}, nullptr});
    in.metrics = {{"albedo_psnr", 25.5}};
    doc = make_export_json(in);
  }
  Mesh mesh;
  testing_util::AnalyticField field;
  Emitters emitters;
  CrfTable crf;
  json doc;
};

TEST_F(ExportJson, PassesItsOwnSchema) { EXPECT_NO_THROW(validate_export_json(doc)); }

TEST_F(ExportJson, ObjectMeansAreAreaWeightedIntegrals) {
  const json& floor = doc["objects"][0];
  EXPECT_EQ(floor["name"], "floor");
  EXPECT_EQ(floor["triangles"], 2);
  EXPECT_NEAR(floor["area"].get<double>(), 1.0, 1e-6);
  // albedo = (x, y, 0.5) over the unit square: mean (0.5, 0.5, 0.5); MC with ~32k points.
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(floor["albedo_mean"][c].get<double>(), 0.5, 0.01);
  EXPECT_NEAR(floor["roughness_mean"].get<double>(), 0.2, 1e-6);
  EXPECT_NEAR(floor["metallic_mean"].get<double>(), 0.0, 1e-9);
  EXPECT_FALSE(floor["emitting"].get<bool>());
  EXPECT_TRUE(floor.contains("parameters"));
  const json& plate = doc["objects"][1];
  EXPECT_NEAR(plate["albedo_mean"][0].get<double>(), 1.0, 1e-6);  // x in [1, 2] clamps to 1
  EXPECT_NEAR(plate["roughness_mean"].get<double>(), 0.5, 1e-6);
  EXPECT_NEAR(plate["metallic_mean"].get<double>(), 1.0, 1e-6);
  EXPECT_TRUE(plate["emitting"].get<bool>());
  EXPECT_FALSE(plate.contains("parameters"));
}

TEST_F(ExportJson, EmittersCarryRadianceAreaAndPower) {
  ASSERT_EQ(doc["emitters"].size(), 1u);
  const json& e = doc["emitters"][0];
  EXPECT_EQ(e["triangle"], 2);
  EXPECT_EQ(e["object"], 1);
  EXPECT_NEAR(e["area"].get<double>(), 0.5, 1e-6);
  EXPECT_NEAR(e["power"][0].get<double>(), 3.0 * 2.0 * kPi * 0.5, 1e-4);
}

TEST_F(ExportJson, CrfAndMetricsAreCopied) {
  EXPECT_EQ(doc["crf"]["samples"], 3);
  EXPECT_NEAR(doc["crf"]["curves"][2][1].get<double>(), 0.6, 1e-6);
  EXPECT_DOUBLE_EQ(doc["metrics"]["albedo_psnr"].get<double>(), 25.5);
}

TEST_F(ExportJson, SchemaViolationsNameTheirPath) {
  auto expect_error = [](json d, const std::string& path) {
    try {
      validate_export_json(d);
      ADD_FAILURE() << "accepted a document with a bad " << path;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
  };
  json d = doc;
  d["objects"][1].erase("roughness_mean");
  expect_error(d, "$.objects[1].roughness_mean");
  d = doc;
  d["emitters"][0]["object"] = 7;
  expect_error(d, "$.emitters[0].object");
  d = doc;
  d["crf"]["curves"][0] = {0.0, 0.7, 0.5};
  expect_error(d, "$.crf.curves[0][2]");
  d = doc;
  d["objects"][0]["albedo_mean"] = {1, 2};
  expect_error(d, "$.objects[0].albedo_mean");
  d = doc;
  d["format"] = "other";
  expect_error(d, "$.format");
}

TEST_F(ExportJson, NoEmittersAndNoCrfAreValid) {
  ExportJsonInputs in;
  in.mesh = &mesh;
  in.field = &field;
  json d = make_export_json(in);
  EXPECT_TRUE(d["crf"].is_null());
  EXPECT_TRUE(d["emitters"].empty());
  EXPECT_NO_THROW(validate_export_json(d));
}

}  // namespace
}  // namespace iif
