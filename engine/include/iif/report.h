// The run report: JSON for machines (`--report FILE`, the rows of a sweep) and a short table for
// people (printed at the end of `iif run`).
//
//   {"status": "ok"|"failed"|"cancelled", "error"?: "...", "seconds": total,
//    "nodes": [{"id", "type", "status": "ran"|"cached"|"skipped"|"failed"|"cancelled", "seconds",
//               "peak_rss_bytes", "key", "reason"?, "cached"?: true, "compute_seconds", "start_s", "end_s"}],
//    "metrics": {"<node>.<metric>": number},
//    "failures"?: [{"node", "type", "message"}], "cancelled"?: [{"node", "type", "reason"}],
//    "missing_outputs"?: {"<output>": "why"}, "warnings"?: [...], "verify_mismatches"?: [...]}
// A node's "reason" is its skip reason, its error (failed) or why it was cancelled.
#pragma once
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "iif/executor.h"

namespace iif {

nlohmann::json report_json(const RunResult& result);
// The inverse of report_json, for the results of runs in other processes (a Slurm task's
// report, collected by `iif sweep --collect`): every field the report holds; the output values
// themselves are not in a report, so `outputs` stays empty. Throws std::runtime_error naming
// the first malformed field.
RunResult run_result_from_report(const nlohmann::json& report);
// Throws std::runtime_error when the file cannot be written (temporary file + rename).
void write_report(const RunResult& result, const std::filesystem::path& file);
// Node | status | seconds | ... (a failed node's error and a cancelled node's reason in
// parentheses), the counts, then the metrics, one per line.
std::string summary_table(const RunResult& result);

}  // namespace iif
