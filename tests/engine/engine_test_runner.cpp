// engine_test_runner GRAPH CACHE_DIR REPORT: runs a graph of test nodes against a disk cache and
// writes the run report plus each output's value ("outputs": {name: number or tensor sum}).
// Used by tests that need several processes on one cache.
#include <cstdio>
#include <fstream>

#include "iif/executor.h"
#include "iif/report.h"
#include "iif/values.h"
#include "test_nodes.h"

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: engine_test_runner GRAPH CACHE_DIR REPORT\n");
    return 2;
  }
  iif::Registry registry = iif::testing::test_registry();
  try {
    iif::Graph g = iif::load_graph(argv[1], registry);
    iif::Cache cache{std::filesystem::path(argv[2])};
    iif::RunOptions opt;
    opt.cache = &cache;
    iif::RunResult r = iif::run_graph(g, registry, opt);
    nlohmann::json report = iif::report_json(r);
    for (const auto& [name, v] : r.outputs) {
      if (auto n = std::dynamic_pointer_cast<const iif::Number>(v)) report["outputs"][name] = n->value;
      if (auto t = std::dynamic_pointer_cast<const iif::Tensor>(v)) {
        double s = 0;
        for (float x : t->data) s += x;
        report["outputs"][name] = s;
      }
    }
    std::ofstream(argv[3]) << report.dump(2);
    return r.ok() ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
}
