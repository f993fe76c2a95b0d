#!/usr/bin/env python3
"""Compares two sweep result folders (DIR/results.json and the reports beside it): the same
variants in the same order, with the same overrides, status, metrics, CSV columns and, per node,
the same cache key. Times and cache hits may differ (that is the point of a shared cache), and so
may the metrics that are timings (`fuse.seconds`, `fuse.rays_per_second`, `lighting.seconds_solve`:
a last name part starting with "seconds" or ending with "per_second"), which are measured, not
computed. Exit 0 when equal, 1 naming every difference.

    compare_sweeps.py LOCAL_DIR SLURM_DIR [--ran-once NODES_JSON]

--ran-once: also require that no disk-cached node (by cache key) ran in more than one of
SLURM_DIR's variants: tasks that run at once on one cache wait for each other's nodes instead of
computing them twice (the cache lock). NODES_JSON is `iif nodes --json`, for the cache policies.
"""
import json
import os
import sys


def load(d):
    with open(os.path.join(d, "results.json")) as f:
        results = json.load(f)["variants"]
    reports = []
    for v in results:
        if "report" not in v:
            reports.append(None)
            continue
        with open(os.path.join(d, v["report"])) as f:
            reports.append(json.load(f))
    with open(os.path.join(d, "results.csv")) as f:
        header = f.readline().strip()
    return results, reports, header


def is_timing(metric):
    last = metric.rsplit(".", 1)[-1]
    return last.startswith("seconds") or last.endswith("per_second")


def computed(metrics):
    return {k: v for k, v in (metrics or {}).items() if not is_timing(k)}


def main(a_dir, b_dir, ran_once_nodes=None):
    a, ra, ha = load(a_dir)
    b, rb, hb = load(b_dir)
    diffs = []
    if [v["name"] for v in a] != [v["name"] for v in b]:
        diffs.append("variants: %s vs %s" % ([v["name"] for v in a], [v["name"] for v in b]))
    if ha != hb:
        diffs.append("CSV columns: %s vs %s" % (ha, hb))
    for k, (va, vb) in enumerate(zip(a, b)):
        name = va["name"]
        for field in ("overrides", "status"):
            if va.get(field) != vb.get(field):
                diffs.append("%s: %s %s vs %s" % (name, field, va.get(field), vb.get(field)))
        ma, mb = computed(va.get("metrics")), computed(vb.get("metrics"))
        if sorted(va.get("metrics", {})) != sorted(vb.get("metrics", {})):
            diffs.append("%s: metric names %s vs %s" % (name, sorted(va.get("metrics", {})), sorted(vb.get("metrics", {}))))
        for m in sorted(set(ma) & set(mb)):
            if ma[m] != mb[m]:
                diffs.append("%s: %s %r vs %r" % (name, m, ma[m], mb[m]))
        if ra[k] is None or rb[k] is None:
            diffs.append("%s: a report is missing" % name)
            continue
        na = {n["id"]: n for n in ra[k]["nodes"]}
        nb = {n["id"]: n for n in rb[k]["nodes"]}
        if sorted(na) != sorted(nb):
            diffs.append("%s: nodes %s vs %s" % (name, sorted(na), sorted(nb)))
        for node in sorted(set(na) & set(nb)):
            if na[node]["key"] != nb[node]["key"]:
                diffs.append("%s: node %s key %s vs %s" % (name, node, na[node]["key"], nb[node]["key"]))
    if ran_once_nodes:
        with open(ran_once_nodes) as f:
            policy = {n["id"]: n["cache"] for n in json.load(f)["nodes"]}
        runs = {}
        for v, r in zip(b, rb):
            for n in (r or {}).get("nodes", []):
                if n["status"] == "ran" and policy.get(n["type"]) == "disk":
                    runs.setdefault((n["id"], n["key"]), []).append(v["name"])
        for (node, key), names in sorted(runs.items()):
            if len(names) > 1:
                diffs.append("node %s (key %s) ran in %d variants: %s" % (node, key, len(names), names))
        print("compare_sweeps: %d disk-cached node results in %s, each computed once: %s"
              % (len(runs), b_dir, all(len(n) == 1 for n in runs.values())))
    if diffs:
        print("compare_sweeps: %s and %s differ:" % (a_dir, b_dir))
        for d in diffs:
            print("  " + d)
        return 1
    nodes = sum(len(r["nodes"]) for r in ra if r)
    metrics = sum(len(computed(v["metrics"])) for v in a)
    timings = sum(len(v["metrics"]) for v in a) - metrics
    print("compare_sweeps: %d variants equal (%d metrics equal, %d timing metrics not compared, %d node keys)"
          % (len(a), metrics, timings, nodes))
    return 0


if __name__ == "__main__":
    args = sys.argv[1:]
    nodes = None
    if len(args) == 4 and args[2] == "--ran-once":
        nodes = args[3]
        args = args[:2]
    if len(args) != 2:
        sys.exit(__doc__)
    sys.exit(main(args[0], args[1], nodes))
