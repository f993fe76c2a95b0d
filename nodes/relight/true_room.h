// The synthetic generator's room of a seed (its true procedural materials and emitters), checked
// against a loaded scene: the oracle / ground-truth nodes (relight.truth, relight.true_emitters)
// are only meaningful for the scene that seed made. A mismatch is a NodeError naming both
// triangle and object counts.
#pragma once
#include <string>

#include "iif/node.h"
#include "scene/scene.h"
#include "synth/room.h"

namespace iif {

inline synth::SynthRoom true_room(const Scene& scene, int64_t seed) {
  synth::SynthRoom room = synth::make_room(uint64_t(seed));
  if (room.mesh.triangles.size() != scene.mesh.triangles.size() || room.mesh.num_objects() != scene.mesh.num_objects())
    throw NodeError("the synthetic room of seed " + std::to_string(seed) + " has " + std::to_string(room.mesh.triangles.size()) +
                    " triangles / " + std::to_string(room.mesh.num_objects()) + " objects, the scene " +
                    std::to_string(scene.mesh.triangles.size()) + " / " + std::to_string(scene.mesh.num_objects()) +
                    ": not the scene this seed makes");
  return room;
}

}  // namespace iif
