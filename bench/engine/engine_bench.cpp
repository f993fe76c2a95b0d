// Engine overhead: a 1000-node chain and a 1000-wide fan-out of trivial nodes (x + 1), run
// without a cache, with a cold memory / disk cache, and re-run warm, against calling the same
// function directly. The `per_node` counter is CPU time per graph node; the runs use one
// thread, so that CPU time is the engine's whole cost even on a loaded machine (docs/benchmarks.md).
//
//   build/bench/engine_bench --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>

#include "iif/executor.h"
#include "iif/values.h"

namespace {

using nlohmann::json;
namespace fs = std::filesystem;

// The node's work, also called directly for the baseline.
iif::ValuePtr inc(const iif::Number* x) { return std::make_shared<iif::Number>((x ? x->value : 0.0) + 1.0); }

const iif::Registry& registry() {
  static iif::Registry r = [] {
    iif::Registry reg = iif::Registry::with_builtins();
    reg.add_node({iif::NodeSchema("bench.inc", 1, "x + 1").optional_input("x", "Number").output("out", "Number"),
                  [](iif::NodeContext& ctx) { ctx.output("out", inc(ctx.input_as<iif::Number>("x").get())); }});
    return reg;
  }();
  return r;
}

std::string name(int i) {
  std::string s("n");
  s += std::to_string(i);
  return s;
}

json chain_doc(int n) {
  json d{{"nodes", json::array()}, {"outputs", {{"last", name(n - 1) + ".out"}}}};
  for (int i = 0; i < n; ++i) {
    json node{{"id", name(i)}, {"type", "bench.inc"}};
    if (i > 0) node["inputs"] = {{"x", name(i - 1) + ".out"}};
    d["nodes"].push_back(node);
  }
  return d;
}

// One source feeding n independent consumers, every consumer a graph output.
json fanout_doc(int n) {
  json d{{"nodes", json::array({{{"id", "src"}, {"type", "bench.inc"}}})}, {"outputs", json::object()}};
  for (int i = 0; i < n; ++i) {
    std::string id = name(i);
    d["nodes"].push_back({{"id", id}, {"type", "bench.inc"}, {"inputs", {{"x", "src.out"}}}});
    d["outputs"][id] = id + ".out";
  }
  return d;
}

const iif::Graph& graph(bool fanout) {
  static iif::Graph chain = iif::build_graph(chain_doc(1000), registry());
  static iif::Graph fan = iif::build_graph(fanout_doc(1000), registry());
  return fanout ? fan : chain;
}

void per_node(benchmark::State& state, size_t nodes) {
  state.counters["per_node"] =
      benchmark::Counter(static_cast<double>(state.iterations() * nodes), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

iif::RunResult run(const iif::Graph& g, iif::Cache* cache) {
  iif::RunOptions opt;
  opt.cache = cache;
  opt.threads = 1;  // all work on the calling thread, so CPU time is the engine's whole cost
  auto r = iif::run_graph(g, registry(), opt);
  if (!r.ok()) throw std::runtime_error(r.error);
  return r;
}

fs::path scratch_dir() {
  static fs::path p = fs::temp_directory_path() / ("iif_engine_bench_" + std::to_string(::getpid()));
  return p;
}

void BM_DirectChain(benchmark::State& state) {
  for (auto _ : state) {
    iif::ValuePtr v = inc(nullptr);
    for (int i = 1; i < 1000; ++i) v = inc(static_cast<const iif::Number*>(v.get()));
    benchmark::DoNotOptimize(v);
  }
  per_node(state, 1000);
}

void BM_DirectFanout(benchmark::State& state) {
  for (auto _ : state) {
    iif::ValuePtr src = inc(nullptr);
    std::vector<iif::ValuePtr> out(1000);
    for (auto& o : out) o = inc(static_cast<const iif::Number*>(src.get()));
    benchmark::DoNotOptimize(out);
  }
  per_node(state, 1001);
}

void BM_Engine(benchmark::State& state, bool fanout, const char* mode) {
  const iif::Graph& g = graph(fanout);
  const size_t n = g.nodes.size();
  const std::string m = mode;
  std::optional<iif::Cache> warm;
  if (m == "memory_warm") {
    warm.emplace();
    run(g, &*warm);
  }
  if (m == "disk_warm") {
    fs::remove_all(scratch_dir());
    iif::Cache c(scratch_dir());
    run(g, &c);
  }
  for (auto _ : state) {
    if (m == "none") {
      benchmark::DoNotOptimize(run(g, nullptr));
    } else if (m == "memory_cold") {
      iif::Cache c;
      benchmark::DoNotOptimize(run(g, &c));
    } else if (m == "memory_warm") {
      benchmark::DoNotOptimize(run(g, &*warm));
    } else if (m == "disk_cold") {
      state.PauseTiming();
      fs::remove_all(scratch_dir());
      state.ResumeTiming();
      iif::Cache c(scratch_dir());
      benchmark::DoNotOptimize(run(g, &c));
    } else if (m == "disk_warm") {
      iif::Cache c(scratch_dir());  // a fresh process: nothing in memory
      auto r = run(g, &c);
      if (r.count(iif::NodeStatus::Ran) != 0) state.SkipWithError("warm run executed nodes");
      benchmark::DoNotOptimize(r);
    }
  }
  per_node(state, n);
  if (m.rfind("disk", 0) == 0) fs::remove_all(scratch_dir());
}

void BM_BuildGraph(benchmark::State& state) {
  json doc = chain_doc(1000);
  for (auto _ : state) benchmark::DoNotOptimize(iif::build_graph(doc, registry()));
  per_node(state, 1000);
}

BENCHMARK(BM_DirectChain)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DirectFanout)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Engine, chain_nocache, false, "none")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Engine, chain_memory_cold, false, "memory_cold")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Engine, chain_disk_cold, false, "disk_cold")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Engine, chain_memory_warm, false, "memory_warm")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Engine, chain_disk_warm, false, "disk_warm")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Engine, fanout_nocache, true, "none")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Engine, fanout_memory_cold, true, "memory_cold")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Engine, fanout_disk_cold, true, "disk_cold")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Engine, fanout_memory_warm, true, "memory_warm")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Engine, fanout_disk_warm, true, "disk_warm")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BuildGraph)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
