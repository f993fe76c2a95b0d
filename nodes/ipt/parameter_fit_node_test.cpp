// ipt.parameter_fit as a node, on the lit room of ipt/lit_room_testing.h read as LDR: a connected
// camera response measured from the exposures (source "exposures") is held and passed on as it
// is; any other connected response is the fit's starting curve, and the fit moves it.
#include <gtest/gtest.h>

#include "iif/testing.h"
#include "ipt/lit_room_testing.h"
#include "ipt/transport_cache_build.h"

namespace iif::ipt {
namespace {

const NodeDef& node() { return testing::builtin_node("ipt.parameter_fit"); }

struct Inputs {
  test_support::LitRoom room;
  std::shared_ptr<Scene> scene;
  std::shared_ptr<TransportCache> cache;
  Inputs() {
    scene = std::shared_ptr<Scene>(test_support::ldr_copy(room, 0.5f).release());
    TransportCacheBuildOptions o;
    o.sampling.diffuse_spp = 16;
    o.sampling.level_spp = {4, 4, 4, 4, 4, 4};
    cache = build_transport_cache(*scene, room.gbuffers, *room.slf, room.truth, nullptr, nullptr, o).cache;
  }
  std::map<std::string, ValuePtr> with(const std::string& source) const {
    // Not the images' response (they are linear): a fit that may move it moves it.
    auto crf = std::make_shared<CameraResponse>(MonotoneCrf::gamma(2.0f, 32), true, source);
    return {{"scene", scene}, {"cache", cache}, {"materials", room.materials}, {"camera_response", crf}};
  }
};

const Inputs& inputs() {
  static const Inputs in;
  return in;
}

TEST(ParameterFitNode, HoldsAResponseTheExposuresMeasured) {
  auto run = testing::run_node(node(), {{"holdout", false}}, inputs().with(kExposuresSource));
  auto out = run.output_as<CameraResponse>("camera_response");
  EXPECT_EQ(out->source, kExposuresSource);
  EXPECT_TRUE(out->fitted);
  const MonotoneCrf in = MonotoneCrf::gamma(2.0f, 32);
  for (int c = 0; c < 3; ++c)
    for (float x : {0.01f, 0.1f, 0.4f, 0.9f}) EXPECT_EQ(out->crf.apply(c, x), in.apply(c, x)) << c << " " << x;
}

TEST(ParameterFitNode, FitsAnyOtherResponseFromWhereItStarts) {
  auto run = testing::run_node(node(), {{"holdout", false}}, inputs().with("fit"));
  auto out = run.output_as<CameraResponse>("camera_response");
  EXPECT_EQ(out->source, "fit");
  const MonotoneCrf in = MonotoneCrf::gamma(2.0f, 32);
  double moved = 0;
  for (int c = 0; c < 3; ++c)
    for (float x : {0.1f, 0.2f, 0.4f}) moved += std::abs(out->crf.apply(c, x) - in.apply(c, x));
  EXPECT_GT(moved, 1e-3) << "the fit moves a response toward the linear images";
  // hold_measured_response false fits a measured one too.
  auto fitted = testing::run_node(node(), {{"holdout", false}, {"hold_measured_response", false}},
                                  inputs().with(kExposuresSource))
                    .output_as<CameraResponse>("camera_response");
  EXPECT_EQ(fitted->source, "fit");
}

}  // namespace
}  // namespace iif::ipt
