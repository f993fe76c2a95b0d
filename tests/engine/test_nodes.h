// Small nodes that exercise the engine in tests and benchmarks (no domain code).
#pragma once
#include <atomic>
#include <string>

#include "iif/registry.h"

namespace iif::testing {

// Registers test.* nodes: const, add, scale, fail, rendezvous, wait_cancel, skip, files, typed,
// tensor, unstable, slow, touch, memory_src, uncached_src.
void add_test_nodes(Registry& registry);
Registry test_registry();  // built-ins + test nodes

// Every run of a test node, by node instance id, since the last reset.
int runs_of(const std::string& node_id);
int total_runs();
void reset_runs();

}  // namespace iif::testing
