#include "test_nodes.h"

#include <chrono>
#include <condition_variable>
#include <fstream>
#include <map>
#include <mutex>
#include <thread>

#include "iif/values.h"

namespace iif::testing {
namespace {

std::mutex g_mutex;
std::map<std::string, int> g_runs;

void count(NodeContext& ctx) {
  std::lock_guard lock(g_mutex);
  ++g_runs[ctx.node_id()];
}

double num(NodeContext& ctx, const char* port) {
  auto v = ctx.input_as<Number>(port);
  return v ? v->value : 0.0;
}

// Rendezvous: each node of a group waits until `count` members have started, so a group of
// nodes can only finish when they run at the same time (a deadlock-free proof of overlap:
// waiting gives up after a timeout and the node reports that it ran alone).
struct Rendezvous {
  std::mutex m;
  std::condition_variable cv;
  std::map<std::string, int> arrived;
} g_rv;

}  // namespace

int runs_of(const std::string& id) {
  std::lock_guard lock(g_mutex);
  auto it = g_runs.find(id);
  return it == g_runs.end() ? 0 : it->second;
}
int total_runs() {
  std::lock_guard lock(g_mutex);
  int n = 0;
  for (auto& [k, v] : g_runs) n += v;
  return n;
}
void reset_runs() {
  std::lock_guard lock(g_mutex);
  g_runs.clear();
  std::lock_guard lock2(g_rv.m);
  g_rv.arrived.clear();
}

void add_test_nodes(Registry& r) {
  r.add_node({NodeSchema("test.const", 1, "Outputs the number `value`.")
                  .output("out", "Number")
                  .param_float("value", 0.0, std::nullopt, std::nullopt, "the number"),
              [](NodeContext& ctx) {
                count(ctx);
                ctx.output("out", std::make_shared<Number>(ctx.param<double>("value")));
              }},
             "test");
  r.add_node({NodeSchema("test.add", 1, "a + b (+ c) + bias; publishes metric `sum`.")
                  .input("a", "Number")
                  .input("b", "Number")
                  .optional_input("c", "Number")
                  .output("out", "Number")
                  .param_float("bias", 0.0, std::nullopt, std::nullopt, "added to the sum"),
              [](NodeContext& ctx) {
                count(ctx);
                double s = num(ctx, "a") + num(ctx, "b") + num(ctx, "c") + ctx.param<double>("bias");
                ctx.metric("sum", s);
                ctx.output("out", std::make_shared<Number>(s));
              }},
             "test");
  r.add_node({NodeSchema("test.scale", 1, "x * factor; publishes metric `value`.")
                  .input("x", "Number")
                  .output("out", "Number")
                  .param_float("factor", 2.0, std::nullopt, std::nullopt, "multiplier"),
              [](NodeContext& ctx) {
                count(ctx);
                double v = num(ctx, "x") * ctx.param<double>("factor");
                ctx.metric("value", v);
                ctx.output("out", std::make_shared<Number>(v));
              }},
             "test");
  r.add_node({NodeSchema("test.fail", 1, "Throws a NodeError with `message`.")
                  .optional_input("x", "Any")
                  .output("out", "Number")
                  .param_string("message", std::string("boom"), "the error message"),
              [](NodeContext& ctx) {
                count(ctx);
                throw NodeError(ctx.param<std::string>("message"));
              }},
             "test");
  r.add_node({NodeSchema("test.rendezvous", 1,
                         "Waits until `count` nodes of `group` have started (at most 10 s); outputs how many it saw.")
                  .optional_input("x", "Number")
                  .output("out", "Number")
                  .param_string("group", std::string("g"), "rendezvous group")
                  .param_int("count", 2, 1, 64, "members to wait for"),
              [](NodeContext& ctx) {
                count(ctx);
                std::string group = ctx.param<std::string>("group");
                int want = static_cast<int>(ctx.param<int64_t>("count"));
                std::unique_lock lock(g_rv.m);
                int seen = ++g_rv.arrived[group];
                g_rv.cv.notify_all();
                g_rv.cv.wait_for(lock, std::chrono::seconds(10), [&] { return g_rv.arrived[group] >= want; });
                seen = g_rv.arrived[group];
                ctx.output("out", std::make_shared<Number>(seen));
              }},
             "test");
  r.add_node({NodeSchema("test.wait_cancel", 1, "Polls check_cancelled() until cancelled (at most 10 s).")
                  .optional_input("x", "Number")
                  .output("out", "Number"),
              [](NodeContext& ctx) {
                count(ctx);
                auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
                while (std::chrono::steady_clock::now() < until) {
                  ctx.check_cancelled();
                  std::this_thread::sleep_for(std::chrono::milliseconds(1));
                }
                throw NodeError("was never cancelled");
              }},
             "test");
  r.add_node({NodeSchema("test.skip", 1, "Passes x through and reports that it skipped.")
                  .input("x", "Number")
                  .output("out", "Number"),
              [](NodeContext& ctx) {
                count(ctx);
                ctx.skip("nothing to do for this input");
                ctx.output("out", ctx.input("x"));
              }},
             "test");
  r.add_node({NodeSchema("test.files", 1, "A FileSet with `name` holding `text`, and a Json summary.")
                  .output("files", "FileSet")
                  .output("summary", "Json")
                  .param_string("name", std::string("a/b.txt"), "relative path")
                  .param_string("text", std::string("hello"), "file content"),
              [](NodeContext& ctx) {
                count(ctx);
                std::string text = ctx.param<std::string>("text");
                FileSet::File f{ctx.param<std::string>("name"), std::vector<unsigned char>(text.begin(), text.end())};
                ctx.output("files", std::make_shared<FileSet>(std::vector<FileSet::File>{f}));
                ctx.output("summary", std::make_shared<Json>(nlohmann::json{{"bytes", text.size()}}));
              }},
             "test");
  r.add_node({NodeSchema("test.typed", 1, "Every parameter type; outputs the parameters as Json.")
                  .optional_input("n", "Number")
                  .output("out", "Json")
                  .param_bool("flag", false, "a bool")
                  .param_int("epochs", 10, 1, 1000, "an int in [1, 1000]")
                  .param_float("rate", 0.5, 0.0, 1.0, "a float in [0, 1]")
                  .param_string("path", std::nullopt, "a required string")
                  .param_enum("mode", "fast", {"fast", "exact"}, "an enum")
                  .param_json("extra", nlohmann::json::object(), "any JSON"),
              [](NodeContext& ctx) {
                count(ctx);
                ctx.output("out", std::make_shared<Json>(ctx.params()));
              }},
             "test");
  r.add_node({NodeSchema("test.tensor", 1, "A [n] tensor of `value`s.")
                  .output("out", "Tensor")
                  .param_int("n", 3, 0, 1 << 20, "length")
                  .param_float("value", 1.0, std::nullopt, std::nullopt, "fill value"),
              [](NodeContext& ctx) {
                count(ctx);
                auto n = ctx.param<int64_t>("n");
                ctx.output("out", std::make_shared<Tensor>(std::vector<int64_t>{n},
                                                           std::vector<float>(n, static_cast<float>(ctx.param<double>("value")))));
              }},
             "test");
  r.add_node({NodeSchema("test.unstable", 1, "Outputs a different number every run (a node that forgot its version).")
                  .output("out", "Number"),
              [](NodeContext& ctx) {
                count(ctx);
                static std::atomic<int> k{0};
                ctx.output("out", std::make_shared<Number>(++k));
              }},
             "test");
  r.add_node({NodeSchema("test.timed_report", 1,
                         "A Json report whose timing fields (seconds, seconds_*, *_seconds, at any depth) differ "
                         "every run; with `unstable`, so does its `count` field.")
                  .output("report", "Json")
                  .param_bool("unstable", false, "also change a field that is not a timing"),
              [](NodeContext& ctx) {
                count(ctx);
                static std::atomic<int> k{0};
                const double t = ++k;
                nlohmann::json rep = {{"psnr", 31.5}, {"seconds", t}, {"seconds_total", t}, {"secondsx", 1},
                                      {"views", {{{"id", 0}, {"solve_seconds", t}}, {{"id", 1}, {"solve_seconds", 2 * t}}}}};
                if (ctx.param<bool>("unstable")) rep["count"] = t;
                ctx.output("report", std::make_shared<Json>(std::move(rep)));
              }},
             "test");
  r.add_node({NodeSchema("test.slow", 1,
                         "Creates the file `marker` (when set), then takes `ms` milliseconds or until the file "
                         "`release` exists; outputs x + `value`. A node visibly in progress, for tests with several "
                         "processes on one cache.")
                  .optional_input("x", "Number")
                  .output("out", "Number")
                  .param_float("value", 0.0, std::nullopt, std::nullopt, "the number")
                  .param_int("ms", 1000, 0, 600000, "the longest it takes")
                  .param_string("marker", std::string(), "file created when the node starts")
                  .param_string("release", std::string(), "file whose existence ends the node early"),
              [](NodeContext& ctx) {
                count(ctx);
                if (auto m = ctx.param<std::string>("marker"); !m.empty()) std::ofstream(m) << "started\n";
                const std::string release = ctx.param<std::string>("release");
                const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(ctx.param<int64_t>("ms"));
                while (std::chrono::steady_clock::now() < until && (release.empty() || !std::ifstream(release))) {
                  ctx.check_cancelled();
                  std::this_thread::sleep_for(std::chrono::milliseconds(10));
                }
                ctx.output("out", std::make_shared<Number>(ctx.param<double>("value") + num(ctx, "x")));
              }},
             "test");
  NodeDef touch{NodeSchema("test.touch", 1, "Creates the file `path` whenever it runs (never cached); outputs x + `value`.")
                    .optional_input("x", "Number")
                    .output("out", "Number")
                    .param_float("value", 0.0, std::nullopt, std::nullopt, "the number")
                    .param_string("path", std::string(), "file to create"),
                [](NodeContext& ctx) {
                  count(ctx);
                  if (auto p = ctx.param<std::string>("path"); !p.empty()) std::ofstream(p) << "ran\n";
                  ctx.output("out", std::make_shared<Number>(ctx.param<double>("value") + num(ctx, "x")));
                }};
  touch.cache = CachePolicy::None;
  r.add_node(std::move(touch), "test");
  NodeDef mem{NodeSchema("test.memory_src", 1, "Like test.const, cached in memory only.")
                  .output("out", "Number")
                  .param_float("value", 0.0, std::nullopt, std::nullopt, "the number"),
              [](NodeContext& ctx) {
                count(ctx);
                ctx.output("out", std::make_shared<Number>(ctx.param<double>("value")));
              }};
  mem.cache = CachePolicy::Memory;
  r.add_node(std::move(mem), "test");
  NodeDef none{NodeSchema("test.uncached_src", 1, "Like test.const, never cached.")
                   .output("out", "Number")
                   .param_float("value", 0.0, std::nullopt, std::nullopt, "the number"),
               [](NodeContext& ctx) {
                 count(ctx);
                 ctx.output("out", std::make_shared<Number>(ctx.param<double>("value")));
               }};
  none.cache = CachePolicy::None;
  r.add_node(std::move(none), "test");
}

Registry test_registry() {
  Registry r = Registry::with_builtins();
  add_test_nodes(r);
  return r;
}

}  // namespace iif::testing
