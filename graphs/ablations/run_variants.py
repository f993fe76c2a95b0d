#!/usr/bin/env python3
"""Runs a sweep file's variants one by one with `iif run` and prints the metric table.

A stop-gap for machines whose `iif` has no `sweep` command yet: it expands the same sweep
format ({"base", "set", "grid", "swaps", "variants"}, graphs/ablations/*.sweep.json) into one
temporary graph per variant, runs them against one cache (so the shared upstream nodes run
once), and prints a Markdown table of the chosen metrics and each run's wall time.

usage: run_variants.py SWEEP.json --iif build/bin/iif --set scene=DIR [--set k=v ...]
                       [--cache DIR] [--metrics a,b,c]
"""
import argparse
import copy
import itertools
import json
import os
import subprocess
import sys
import tempfile
import time

DEFAULT_METRICS = ["eval.albedo_gt_affine_psnr", "eval.albedo_gt_affine_ssim", "eval.albedo_gt_affine_l2",
                   "eval.albedo_psnr", "eval.albedo_scaled_psnr", "eval.roughness_l2", "eval.metallic_l2"]


def apply_swap(graph, swap):
    for node_id, spec in swap.items():
        for n in graph["nodes"]:
            if n["id"] == node_id:
                n["type"] = spec["type"]
                n["params"] = dict(spec.get("params", {}))
                break
        else:
            sys.exit("swap names unknown node '%s'" % node_id)


def expand(sweep):
    """[(name, set-dict, swap-dict)] in file order: variants, else grid x swaps."""
    base_set = sweep.get("set", {})
    out = []
    if "variants" in sweep:
        for v in sweep["variants"]:
            s = dict(base_set)
            s.update(v.get("set", {}))
            out.append((v["name"], s, v.get("swap", {})))
        return out
    grid = sweep.get("grid", {})
    keys = list(grid)
    swaps = [(None, {})]
    for node_id, alts in sweep.get("swaps", {}).items():
        swaps = [(alt["type"], {node_id: alt}) for alt in alts]
    for values in itertools.product(*[grid[k] for k in keys]) if keys else [()]:
        for label, sw in swaps:
            s = dict(base_set)
            s.update(dict(zip(keys, values)))
            name = ", ".join("%s=%s" % kv for kv in zip(keys, values))
            if label:
                name = (name + ", " if name else "") + label
            out.append((name or "base", s, sw))
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("sweep")
    ap.add_argument("--iif", default="build/bin/iif")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--cache", default=None)
    ap.add_argument("--metrics", default=",".join(DEFAULT_METRICS))
    ap.add_argument("--json", default=None, help="also write the table as JSON here")
    a = ap.parse_args()
    sweep = json.load(open(a.sweep))
    base_path = os.path.join(os.path.dirname(os.path.abspath(a.sweep)), sweep["base"])
    base = json.load(open(base_path))
    metrics = a.metrics.split(",")
    tmp = tempfile.mkdtemp(prefix="iif_variants_")
    rows = []
    for i, (name, sets, swap) in enumerate(expand(sweep)):
        g = copy.deepcopy(base)
        apply_swap(g, swap)
        gpath = os.path.join(tmp, "variant%d.json" % i)
        json.dump(g, open(gpath, "w"), indent=1)
        report = os.path.join(tmp, "report%d.json" % i)
        cmd = [a.iif, "run", gpath, "--quiet", "--report", report]
        for kv in a.set:
            cmd += ["--set", kv]
        for k, v in sets.items():
            cmd += ["--set", "%s=%s" % (k, json.dumps(v))]
        if a.cache:
            cmd += ["--cache", a.cache]
        t0 = time.time()
        r = subprocess.run(cmd, capture_output=True, text=True)
        wall = time.time() - t0
        if r.returncode != 0:
            print("variant '%s' failed:\n%s" % (name, r.stderr[-2000:]), file=sys.stderr)
            rows.append((name, {}, wall))
            continue
        rep = json.load(open(report))
        rows.append((name, rep.get("metrics", {}), wall))
    print("| variant | " + " | ".join(m.split(".", 1)[-1] for m in metrics) + " | wall s |")
    print("|---|" + "---|" * (len(metrics) + 1))
    for name, m, wall in rows:
        cells = []
        for k in metrics:
            v = m.get(k)
            cells.append("n/a" if v is None else ("%.3g" % v if abs(v) < 0.01 else "%.4g" % v))
        print("| %s | %s | %.1f |" % (name, " | ".join(cells), wall))
    if a.json:
        json.dump([{"variant": n, "metrics": m, "wall_s": w} for n, m, w in rows], open(a.json, "w"), indent=1)


if __name__ == "__main__":
    main()
