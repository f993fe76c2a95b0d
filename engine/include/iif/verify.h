// What `iif run --verify` compares. A recomputed output must equal its cached value, except for
// the time it took: a Json output's timing fields (a node's report often holds them) differ on
// every run without the node having changed. Timing fields follow the naming convention that
// the nodes and the run report use: `seconds`, `seconds_<what>` and `<what>_seconds`.
// (Metrics are never compared: they go to the report, not into outputs.)
#pragma once
#include <string_view>

#include "iif/hash.h"
#include "iif/value.h"

namespace iif {

// "seconds", "seconds_total", "solve_seconds": yes. "secondsx", "time", "psnr": no.
bool is_timing_name(std::string_view name);

// content_hash(), except that a Json value is hashed without the object members, at any depth,
// whose names are timing names.
Hash128 verify_hash(const Value& value);

}  // namespace iif
