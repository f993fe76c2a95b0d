// Run reports (see report.h for the format).
#include "iif/report.h"

#include <unistd.h>

#include <cstdio>
#include <fstream>

namespace iif {

namespace {
const char* status_name(RunResult::Status s) {
  switch (s) {
    case RunResult::Status::Ok: return "ok";
    case RunResult::Status::Failed: return "failed";
    case RunResult::Status::Cancelled: return "cancelled";
  }
  return "?";
}
}  // namespace

nlohmann::json report_json(const RunResult& r) {
  nlohmann::json nodes = nlohmann::json::array();
  for (const auto& n : r.nodes) {
    nlohmann::json j{{"id", n.id},
                     {"type", n.type},
                     {"status", to_string(n.status)},
                     {"seconds", n.seconds},
                     {"compute_seconds", n.compute_seconds},
                     {"peak_rss_bytes", n.peak_rss_bytes},
                     {"key", n.key.hex()},
                     {"start_s", n.start_s},
                     {"end_s", n.end_s}};
    if (!n.reason.empty()) j["reason"] = n.reason;
    if (n.from_cache) j["cached"] = true;
    nodes.push_back(std::move(j));
  }
  nlohmann::json j{{"status", status_name(r.status)}, {"seconds", r.seconds}, {"nodes", nodes}, {"metrics", r.metrics}};
  if (!r.error.empty()) j["error"] = r.error;
  if (!r.failures.empty()) {
    nlohmann::json f = nlohmann::json::array();
    for (const auto& x : r.failures) f.push_back({{"node", x.node}, {"type", x.type}, {"message", x.message}});
    j["failures"] = std::move(f);
  }
  if (!r.cancelled.empty()) {
    nlohmann::json c = nlohmann::json::array();
    for (const auto& x : r.cancelled) c.push_back({{"node", x.node}, {"type", x.type}, {"reason", x.reason}});
    j["cancelled"] = std::move(c);
  }
  if (!r.missing_outputs.empty()) j["missing_outputs"] = r.missing_outputs;
  if (!r.warnings.empty()) j["warnings"] = r.warnings;
  if (!r.verify_mismatches.empty()) j["verify_mismatches"] = r.verify_mismatches;
  return j;
}

namespace {
RunResult::Status run_status_of(const std::string& s) {
  if (s == "ok") return RunResult::Status::Ok;
  if (s == "failed") return RunResult::Status::Failed;
  if (s == "cancelled") return RunResult::Status::Cancelled;
  throw std::runtime_error("status: unknown run status '" + s + "'");
}
NodeStatus node_status_of(const std::string& s) {
  for (NodeStatus n : {NodeStatus::Ran, NodeStatus::Cached, NodeStatus::Skipped, NodeStatus::Failed, NodeStatus::Cancelled})
    if (s == to_string(n)) return n;
  throw std::runtime_error("nodes[].status: unknown node status '" + s + "'");
}
}  // namespace

RunResult run_result_from_report(const nlohmann::json& j) {
  RunResult r;
  try {
    r.status = run_status_of(j.at("status").get<std::string>());
    r.seconds = j.at("seconds").get<double>();
    r.error = j.value("error", std::string());
    for (const auto& n : j.at("nodes")) {
      NodeRecord rec;
      rec.id = n.at("id").get<std::string>();
      rec.type = n.at("type").get<std::string>();
      rec.status = node_status_of(n.at("status").get<std::string>());
      rec.seconds = n.at("seconds").get<double>();
      rec.compute_seconds = n.at("compute_seconds").get<double>();
      rec.peak_rss_bytes = n.value("peak_rss_bytes", uint64_t{0});
      if (!Hash128::from_hex(n.at("key").get<std::string>(), rec.key))
        throw std::runtime_error("nodes[" + rec.id + "].key: not 32 hex digits");
      rec.start_s = n.value("start_s", 0.0);
      rec.end_s = n.value("end_s", 0.0);
      rec.reason = n.value("reason", std::string());
      rec.from_cache = n.value("cached", false);
      r.nodes.push_back(std::move(rec));
    }
    r.metrics = j.at("metrics").get<std::map<std::string, double>>();
    // A node's own metrics are the run's "<node>.<metric>" entries under its id.
    for (auto& rec : r.nodes)
      for (const auto& [name, v] : r.metrics)
        if (name.size() > rec.id.size() + 1 && name.compare(0, rec.id.size() + 1, rec.id + ".") == 0)
          rec.metrics[name.substr(rec.id.size() + 1)] = v;
    for (const auto& f : j.value("failures", nlohmann::json::array()))
      r.failures.push_back({f.at("node").get<std::string>(), f.at("type").get<std::string>(), f.at("message").get<std::string>()});
    for (const auto& c : j.value("cancelled", nlohmann::json::array()))
      r.cancelled.push_back({c.at("node").get<std::string>(), c.at("type").get<std::string>(), c.at("reason").get<std::string>()});
    r.missing_outputs = j.value("missing_outputs", std::map<std::string, std::string>());
    r.warnings = j.value("warnings", std::vector<std::string>());
    r.verify_mismatches = j.value("verify_mismatches", std::vector<std::string>());
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(std::string("malformed run report: ") + e.what());
  }
  return r;
}

void write_report(const RunResult& result, const std::filesystem::path& file) {
  std::error_code ec;
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path(), ec);
  std::filesystem::path tmp = file;
  tmp += ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp);
    if (!out) throw std::runtime_error("cannot write report " + file.string());
    out << report_json(result).dump(2) << "\n";
    if (!out) throw std::runtime_error("cannot write report " + file.string());
  }
  std::filesystem::rename(tmp, file, ec);
  if (ec) throw std::runtime_error("cannot write report " + file.string() + ": " + ec.message());
}

std::string summary_table(const RunResult& r) {
  std::string s;
  char line[512];
  size_t w = 4;
  for (const auto& n : r.nodes) w = std::max(w, n.id.size());
  w = std::min<size_t>(w, 40);
  std::snprintf(line, sizeof line, "%-*s  %-9s  %9s  %9s  %s\n", static_cast<int>(w), "node", "status", "seconds",
                "peak MiB", "type");
  s += line;
  for (const auto& n : r.nodes) {
    std::snprintf(line, sizeof line, "%-*s  %-9s  %9.3f  %9.1f  %s%s%s\n", static_cast<int>(w), n.id.c_str(),
                  to_string(n.status), n.seconds, static_cast<double>(n.peak_rss_bytes) / (1024.0 * 1024.0),
                  n.type.c_str(), n.reason.empty() ? "" : "  (", n.reason.empty() ? "" : (n.reason + ")").c_str());
    s += line;
  }
  std::string failed;
  if (!r.failures.empty() || !r.cancelled.empty())
    failed = ", " + std::to_string(r.failures.size()) + " failed, " + std::to_string(r.cancelled.size()) + " cancelled";
  std::snprintf(line, sizeof line, "%zu ran, %zu cached, %zu skipped%s in %.3f s\n", r.count(NodeStatus::Ran),
                r.count(NodeStatus::Cached), r.count(NodeStatus::Skipped), failed.c_str(), r.seconds);
  s += line;
  for (const auto& [name, v] : r.metrics) {
    std::snprintf(line, sizeof line, "  %-40s %.6g\n", name.c_str(), v);
    s += line;
  }
  return s;
}

}  // namespace iif
