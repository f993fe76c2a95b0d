// The ports every node that can stand in the fusion slot ("fuse" in graphs/fusion.json) shares
// with fusion.ngp_match, so that sweeps can swap them: inputs scene, gbuffers, candidates,
// segments, alignment (those a node does not need are optional), outputs field and alignment.
#pragma once
#include <initializer_list>
#include <string>

#include "fusion/alignment.h"
#include "iif/node.h"

namespace iif {

inline NodeSchema fusion_slot_schema(std::string id, int version, std::string doc,
                                     std::initializer_list<const char*> required) {
  NodeSchema s(std::move(id), version, std::move(doc));
  auto needs = [&](const char* port) {
    for (const char* r : required)
      if (std::string(r) == port) return true;
    return false;
  };
  const std::pair<const char*, const char*> ports[] = {{"scene", "Scene"},
                                                       {"gbuffers", "GBuffers"},
                                                       {"candidates", "Candidates"},
                                                       {"segments", "Segments"},
                                                       {"alignment", "Alignment"}};
  for (const auto& [name, type] : ports) {
    if (needs(name))
      s.input(name, type);
    else
      s.optional_input(name, type, "unused by this node (kept for graph-slot compatibility)");
  }
  s.output("field", "MaterialField", "the fused material").output("alignment", "Alignment", "passed through");
  return s;
}

// The alignment output of a baseline: the input unchanged, or identity when none is connected.
inline void pass_alignment(NodeContext& ctx, int S, int K) {
  if (auto a = ctx.input_as<Alignment>("alignment"))
    ctx.output("alignment", a);
  else
    ctx.output("alignment", std::make_shared<Alignment>(Alignment::identity(S, K)));
}

}  // namespace iif
