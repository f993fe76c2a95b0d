// ipt.exposure_response as a node with `only_with_brackets`, as graphs/iif.json runs it: views
// without a bracket (none 3 stops or more under the median exposure, ipt/brackets.h) are a normal
// capture: the guess passed on, an info line and no warning, even where the exposures spread over
// more than 3 stops. With a bracket it tries, and views that give too few correspondences are a
// warning.
#include <gtest/gtest.h>

#include <algorithm>

#include "iif/testing.h"
#include "ipt/lit_room_testing.h"

namespace iif::ipt {
namespace {

bool any_warning(const testing::NodeRun& run) {
  return std::any_of(run.log.begin(), run.log.end(), [](const std::string& l) { return l.rfind("warning:", 0) == 0; });
}

TEST(ExposureResponseNode, OnlyWithBracketsACaptureWithoutOneIsAnInfoLine) {
  const test_support::LitRoom room;
  auto gbuffers = std::make_shared<GBuffers>();
  gbuffers->views = room.gbuffers.views;
  const NodeDef& node = testing::builtin_node("ipt.exposure_response");
  const nlohmann::json params = {{"only_with_brackets", true}};

  // Exposures 4, 1, 0.4: a spread of 10x, but the darkest is 2.5x under the median: no bracket.
  std::shared_ptr<Scene> wide(test_support::ldr_copy(room, 0.5f).release());
  wide->views[0].exposure = 4.0f;
  wide->views[2].exposure = 0.4f;
  auto run = testing::run_node(node, params, {{"scene", wide}, {"gbuffers", gbuffers}});
  auto r = run.output_as<CameraResponse>("camera_response");
  EXPECT_EQ(r->source, "gamma guess");
  EXPECT_FALSE(r->fitted);
  EXPECT_EQ(run.metrics.at("determined"), 0.0);
  EXPECT_FALSE(any_warning(run));
  EXPECT_TRUE(std::any_of(run.log.begin(), run.log.end(), [](const std::string& l) { return l.find("no exposure bracket") != std::string::npos; }));
  for (float x : {0.05f, 0.3f, 0.8f}) EXPECT_EQ(r->crf.apply(0, x), MonotoneCrf::gamma(2.2f).apply(0, x));

  // A bracket (1/16 against a median of 1): the node tries; three small views hold too few
  // correspondences, which is a warning.
  std::shared_ptr<Scene> bracketed(test_support::ldr_copy(room, 0.5f).release());
  bracketed->views[2].exposure = 1.0f / 16;
  auto sparse = testing::run_node(node, params, {{"scene", bracketed}, {"gbuffers", gbuffers}});
  EXPECT_EQ(sparse.metrics.at("determined"), 0.0);
  EXPECT_TRUE(any_warning(sparse));
  EXPECT_TRUE(sparse.metrics.count("readings_r")) << "it matched pixels";
}

}  // namespace
}  // namespace iif::ipt
