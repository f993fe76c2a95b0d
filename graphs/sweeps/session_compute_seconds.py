#!/usr/bin/python3
"""Re-price `iif sweep` rows with node times measured in this session only.

A sweep that shares a disk cache (--cache) reports, for a node taken from the cache, the compute
time recorded when the node first ran: possibly on another day, under another load. On a shared
host that makes `compute_seconds` mix loads (a node costing 17 s idle costs 60 s at load 15).
This script gives every node the time of a run in the given sweep folders where that node
(same cache key) actually ran, and writes a results.json whose `compute_seconds` is that sum
(`compute_seconds_cache_meta` keeps the original). Pass a `--no-cache` run of the default
variant as one of the folders so that every shared node has a measured time.

usage: session_compute_seconds.py [--by-id REPORT.json [--alias ID=REPORT_ID]...] OUT.json SWEEP_DIR [SWEEP_DIR...]
  (the first SWEEP_DIR's rows are re-priced; all folders' variants/*.report.json supply times;
  --by-id: a node no folder ran under its key takes the time of the node with its id in REPORT,
  for a reference run of a graph that has since changed upstream of that node; --alias: node ID
  takes the time of REPORT_ID instead, where the graph moved that work to another node)
"""
import glob
import json
import os
import sys


def main(argv):
    if len(argv) < 3:
        sys.exit(__doc__)
    by_id = {}
    if argv[1] == "--by-id":
        by_id = {n["id"]: n["compute_seconds"] for n in json.load(open(argv[2]))["nodes"] if n.get("status") == "ran"}
        argv = argv[:1] + argv[3:]
        while argv[1] == "--alias":
            old, new = argv[2].split("=", 1)
            by_id[old] = by_id[new]
            argv = argv[:1] + argv[3:]
    out, dirs = argv[1], argv[2:]
    ran = {}  # node cache key -> compute seconds of a run where it ran
    for d in dirs:
        for f in sorted(glob.glob(os.path.join(d, "variants", "*.report.json"))):
            for n in json.load(open(f))["nodes"]:
                if n.get("status") == "ran":
                    ran.setdefault(n["key"], n["compute_seconds"])
    results = json.load(open(os.path.join(dirs[0], "results.json")))
    rows = results["variants"]
    reports = sorted(glob.glob(os.path.join(dirs[0], "variants", "*.report.json")),
                     key=lambda f: int(os.path.basename(f).split("-", 1)[0]))
    if len(reports) != len(rows):
        sys.exit("%s: %d rows but %d reports" % (dirs[0], len(rows), len(reports)))
    for row, f in zip(rows, reports):
        total, missing = 0.0, []
        for n in json.load(open(f))["nodes"]:
            if n.get("status") == "skipped":
                continue
            t = n["compute_seconds"] if n.get("status") == "ran" else ran.get(n["key"], by_id.get(n["id"]))
            if t is None:
                missing.append(n["id"])
                t = n["compute_seconds"]
            total += t
            row.setdefault("node_seconds_session", {})[n["id"]] = t
        row["compute_seconds_cache_meta"] = row["compute_seconds"]
        row["compute_seconds"] = total
        if missing:
            print("%s: no run in these folders computed %s; kept the cache's time" % (row["name"], ", ".join(missing)))
    json.dump(results, open(out, "w"), indent=1)
    print("wrote %s (%d rows)" % (out, len(rows)))


if __name__ == "__main__":
    main(sys.argv)
