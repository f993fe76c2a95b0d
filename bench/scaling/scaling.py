#!/usr/bin/env python3
"""The scaling benchmark (issue 14): the main graph, cold, over a ladder of scene sizes; per node
its seconds and the process's peak RSS when it finished, per run the wall and CPU seconds; then
the log-log slope of each node's seconds against the scene's pixel count, a table and a plot.

    /usr/bin/python3 bench/scaling/scaling.py [--iif build/bin/iif] [--out out/scaling]
        [--rungs demo:8,demo:16,demo:32,large:8,large:24] [--threads 2] [--graph graphs/iif.json]
        [--make-spp N]

A rung is PRESET:VIEWS (`iif scene make --preset PRESET --views VIEWS`: demo is 160x120, large
640x320; large:200 is the method's own scene size, the top rung of the issue's ladder). Scenes
are made once under OUT/scenes/ and kept (`--make-spp N` renders their images at N samples instead
of the preset's 64: large:200 takes ~100 min at 64 and ~45 at 16, and 16 is the fewest that
still make images a camera records, docs/synthetic-data.md); every run gets a fresh cache (cold: each node
computes), so re-running the benchmark re-runs the pipeline but not the scene generation.
Writes OUT/scaling.json, OUT/scaling.md (docs/benchmarks.md, "Scaling with the scene") and
OUT/scaling.png (seconds against pixels per stage, log-log; needs python3-matplotlib).

Per-node CPU seconds are not measured (nodes run concurrently on the TBB pool, so a node's CPU
time is not separable from the process's); the run's CPU seconds are the child process's
user + system time. Peak RSS per node is the process's high-water mark when the node finished
(monotone over a run), so the node that raises it is the one whose value jumps.
"""
import argparse
import json
import math
import os
import resource
import shutil
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
RESOLUTION = {"tiny": (64, 48), "demo": (160, 120), "large": (640, 320)}  # synth presets (docs/synthetic-data.md)

# Stages of graphs/iif.json, in pipeline order, as the nodes a table row sums.
STAGES = [
    ("G-buffers, candidates, segments, alignment", ["gbuffer", "candidates", "segments", "align"]),
    ("fusion (NGP distribution matching)", ["fuse"]),
    ("camera-response pass", ["crf_slf", "crf_lighting", "crf_complete_slf", "crf_cache", "crf_fit"]),
    ("final pass", ["slf", "lighting", "complete_slf", "cache", "fit", "resolve_slf", "resolve_lighting"]),
    ("material maps", ["final_maps"]),  # both map sets from one pass (fusion.render_maps' base_maps)
    ("evaluation", ["fused_eval", "eval", "render_eval", "emitter_eval"]),
    ("export and relight", ["export_json", "export_maps", "export_gltf", "relight"]),
]


def parse_rung(text):
    preset, _, views = text.partition(":")
    if preset not in RESOLUTION or not views.isdigit() or int(views) < 1:
        sys.exit(f"scaling.py: rung '{text}': expected PRESET:VIEWS with PRESET one of {sorted(RESOLUTION)}")
    w, h = RESOLUTION[preset]
    return {"name": text, "preset": preset, "views": int(views), "pixels": int(views) * w * h}


def run_logged(cmd, log_path):
    """Runs cmd with its output in log_path; returns (exit code, wall s, CPU s)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.monotonic()
    with open(log_path, "w") as log:
        log.write("$ " + " ".join(cmd) + "\n")
        log.flush()
        rc = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT).returncode
    wall = time.monotonic() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return rc, wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def make_scene(iif, rung, scenes_dir, spp=None):
    folder = os.path.join(scenes_dir, rung["name"].replace(":", "-"))
    if os.path.exists(os.path.join(folder, "scene.obj")):
        return folder, None
    tmp = folder + ".partial"
    shutil.rmtree(tmp, ignore_errors=True)
    cmd = [iif, "scene", "make", "--out", tmp, "--preset", rung["preset"], "--views", str(rung["views"]), "--quiet"]
    rc, wall, _ = run_logged(cmd + (["--spp", str(spp)] if spp else []), folder + ".make.log")
    if rc != 0:
        sys.exit(f"scaling.py: making {rung['name']} failed (exit {rc}); see {folder}.make.log")
    os.replace(tmp, folder)  # a scene folder exists only once it is complete
    return folder, wall


def run_pipeline(args, rung, scene):
    out = os.path.join(args.out, "runs", rung["name"].replace(":", "-"))
    cache = os.path.join(out, "cache")
    shutil.rmtree(out, ignore_errors=True)
    os.makedirs(out)
    report = os.path.join(out, "report.json")
    rc, wall, cpu = run_logged([args.iif, "run", args.graph, "--set", f"scene={scene}", "--cache", cache,
                                     "--out", os.path.join(out, "out"), "--report", report,
                                     "--threads", str(args.threads), "--quiet"], os.path.join(out, "run.log"))
    shutil.rmtree(cache, ignore_errors=True)  # gigabytes at the top rungs; the report keeps the numbers
    if rc != 0 or not os.path.exists(report):
        return {"status": f"failed (exit {rc}, see {out}/run.log)", "wall_seconds": wall, "cpu_seconds": cpu}
    with open(report) as f:
        rep = json.load(f)
    nodes = {n["id"]: {"seconds": n.get("seconds", 0.0), "peak_rss_bytes": n.get("peak_rss_bytes", 0),
                       "status": n.get("status")} for n in rep["nodes"]}
    metrics = rep.get("metrics", {})
    keep = ["fused_eval.albedo_gt_affine_psnr", "eval.albedo_psnr", "render_eval.rgb_ldr_psnr"]
    rss = max((n["peak_rss_bytes"] for n in nodes.values()), default=0)  # the run's high-water mark
    return {"status": "ok", "wall_seconds": wall, "cpu_seconds": cpu, "peak_rss_bytes": rss, "nodes": nodes,
            "metrics": {k: metrics[k] for k in keep if k in metrics}}


def loglog_slope(xs, ys):
    """Least-squares slope of log y against log x (None with fewer than two positive points)."""
    pts = [(math.log(x), math.log(y)) for x, y in zip(xs, ys) if x > 0 and y > 0]
    if len(pts) < 2:
        return None
    mx = sum(p[0] for p in pts) / len(pts)
    my = sum(p[1] for p in pts) / len(pts)
    sxx = sum((p[0] - mx) ** 2 for p in pts)
    return None if sxx == 0 else sum((p[0] - mx) * (p[1] - my) for p in pts) / sxx


def stage_seconds(run, names):
    return sum(run["nodes"][n]["seconds"] for n in names if n in run.get("nodes", {}))


def write_table(rows, path):
    ok = [r for r in rows if r["run"]["status"] == "ok"]
    lines = ["| rung | views | pixels | wall s | CPU s | peak RSS GiB | fused gt_affine | final albedo | rgb_ldr |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        run = r["run"]
        m = run.get("metrics", {})
        fmt = lambda k: f"{m[k]:.2f}" if k in m else "–"
        lines.append(f"| {r['rung']['name']} | {r['rung']['views']} | {r['rung']['pixels'] / 1e6:.2f} M | "
                     f"{run['wall_seconds']:.0f} | {run['cpu_seconds']:.0f} | "
                     f"{run.get('peak_rss_bytes', 0) / 2**30:.2f} | {fmt('fused_eval.albedo_gt_affine_psnr')} | "
                     f"{fmt('eval.albedo_psnr')} | {fmt('render_eval.rgb_ldr_psnr')} |"
                     + ("" if run["status"] == "ok" else f" {run['status']}"))
    lines += ["", "| stage | " + " | ".join(r["rung"]["name"] for r in ok) + " | slope vs pixels |",
              "|---|" + "---|" * len(ok) + "---|"]
    pixels = [r["rung"]["pixels"] for r in ok]
    for label, names in STAGES + [("whole run (node seconds)", None)]:
        secs = [sum(n["seconds"] for n in r["run"]["nodes"].values()) if names is None else stage_seconds(r["run"], names)
                for r in ok]
        slope = loglog_slope(pixels, secs)
        lines.append(f"| {label} | " + " | ".join(f"{s:.1f}" for s in secs) + f" | {'–' if slope is None else f'{slope:.2f}'} |")
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
    return "\n".join(lines)


def write_plot(rows, path):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("scaling.py: python3-matplotlib not installed: no plot", file=sys.stderr)
        return False
    ok = [r for r in rows if r["run"]["status"] == "ok"]
    pixels = [r["rung"]["pixels"] for r in ok]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for label, names in STAGES:
        secs = [stage_seconds(r["run"], names) for r in ok]
        if any(s > 0 for s in secs):
            ax.plot(pixels, [max(s, 1e-2) for s in secs], marker="o", label=label)
    ax.plot(pixels, [r["run"]["wall_seconds"] for r in ok], marker="s", color="black", linestyle="--", label="wall (whole run)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("pixels (views x width x height)")
    ax.set_ylabel("seconds (sum of the stage's node seconds)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return True


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--iif", default=os.path.join(ROOT, "build", "bin", "iif"))
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "scaling"))
    ap.add_argument("--rungs", default="demo:8,demo:16,demo:32,large:8,large:24")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--graph", default=os.path.join(ROOT, "graphs", "iif.json"))
    ap.add_argument("--make-spp", type=int, default=None,
                    help="samples per pixel of the scenes' images when they are made (default: the preset's)")
    args = ap.parse_args()
    rungs = sorted((parse_rung(t) for t in args.rungs.split(",")), key=lambda r: r["pixels"])
    os.makedirs(os.path.join(args.out, "scenes"), exist_ok=True)
    rows = []
    for rung in rungs:
        scene, make_wall = make_scene(args.iif, rung, os.path.join(args.out, "scenes"), args.make_spp)
        run = run_pipeline(args, rung, scene)
        rows.append({"rung": rung, "scene": scene, "make_seconds": make_wall, "run": run})
        print(f"{rung['name']:>10}  {rung['pixels'] / 1e6:6.2f} M px  {run['status']:>6}  wall {run['wall_seconds']:7.1f} s  "
              f"CPU {run['cpu_seconds']:7.1f} s  peak RSS {run.get('peak_rss_bytes', 0) / 2**30:5.2f} GiB", flush=True)
        with open(os.path.join(args.out, "scaling.json"), "w") as f:  # after every rung: a stopped run keeps what it has
            json.dump({"graph": args.graph, "threads": args.threads, "rows": rows}, f, indent=1)
    print(write_table(rows, os.path.join(args.out, "scaling.md")))
    if write_plot(rows, os.path.join(args.out, "scaling.png")):
        print(f"plot: {os.path.join(args.out, 'scaling.png')}")
    return 0 if all(r["run"]["status"] == "ok" for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
