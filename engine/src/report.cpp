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
