#!/usr/bin/python3
"""The held-out protocol: the whole benchmark family through the main graph, one table.

    /usr/bin/python3 bench/family/protocol.py [--iif build/bin/iif] [--out OUT] [--rungs medium]
                                               [--split held-out|tune|all] [--scenes a,b] [--threads 2]
                                               [--inputs ldr,hdr,ldr-bracket,ldr-aeb] [--set-file graphs/sets/X.json]...
                                               [--graph graphs/iif.json] [--no-own-ceiling]

Scenes (docs/results.md, "Held-out protocol"):
  tune      demo (our generator, seed 0) and the Cycles room `studio`: defaults and set files
            are chosen on these only;
  held-out  the Cycles rooms gallery, office, loft (bench/cycles/) and the generator's demo
            preset at seeds 1 and 2 (other layouts, materials and lights; never tuned on).
For every scene and prior rung (easy / medium / hard, `iif scene priors --difficulty`), the main
graph runs exactly as a user runs it, with only the scene and the candidate version set:
    iif run graphs/iif.json --set scene=DIR --set candidates.version=RUNG
(HDR input, `--inputs hdr`: plus `--set scene.images=hdr`, which reads the scene's train/ImageHDR/;
`--inputs ldr-bracket`: the LDR with every 4th view from view 1 six stops darker, a capture with
exposure brackets, derived by bench/family/bracket.py into OUT/scenes/; `--inputs ldr-aeb`: the
LDR plus a frame six stops darker at every view's pose, added as new views, bracket.py --every 1
--first 0 --add),
plus the scene's re-render ceiling (graphs/rerender_floor.json for generator scenes,
graphs/rerender_ceiling.json for Cycles rooms: a second, independently seeded Cycles render),
and for the Cycles rooms the ceiling through our own evaluation ("own ceiling": a perfect
reconstruction as our field, path tracer and BRDF hold it: the field fused from ideal candidates,
frozen, under the true emitters and response; graphs/ablations/rerender_oracles.sweep.json's
last variant; --no-own-ceiling skips it). One cache (OUT/cache) serves every run, so a
re-run computes only what is missing. Writes OUT/results.json and OUT/results.md (per scene and
rung: fused and final albedo_psnr, gt_affine, roughness_l2, metallic_l2, emission_iou / log-L2,
rgb_ldr / rgb_hdr, the ceiling, crf_l2, the worst emitter's power factor max(solved/true, true/solved)
over the true emitting objects (eval.emitters against <scene>/truth/emitters.json), run time; then the
mean and the worst scene of the split).
"""
import argparse
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))

TUNE = ["demo", "cycles:studio"]
HELD_OUT = ["cycles:gallery", "cycles:office", "cycles:loft", "synth:1", "synth:2"]
RUNGS = ["easy", "medium", "hard"]
EVAL_VIEW_STRIDE = 8  # graphs/iif.json's render_eval.view_stride

# (column, metric key in the run report, higher is better)
COLUMNS = [
    ("fused albedo", "fused_eval.albedo_psnr", True),
    ("final albedo", "eval.albedo_psnr", True),
    ("gt_affine", "eval.albedo_gt_affine_psnr", True),
    ("roughness_l2", "eval.roughness_l2", False),
    ("metallic_l2", "eval.metallic_l2", False),
    ("emission_iou", "render_eval.emission_iou", True),
    ("emission log-L2", "render_eval.emission_log_l2", False),
    ("rgb_ldr", "render_eval.rgb_ldr_psnr", True),
    ("rgb_hdr", "render_eval.rgb_hdr_psnr", True),
    ("crf_l2", "render_eval.crf_l2", False),
    ("power ×", "emitter_eval.emitter_worst_power_factor", False),
]


def run(cmd, log):
    log.write("$ " + " ".join(cmd) + "\n")
    log.flush()
    r = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT)
    return r.returncode


def capture(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.stderr.write(r.stdout + r.stderr)
        raise SystemExit("failed: " + " ".join(cmd))
    return r.stdout


def cache_dir():
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "iif")


def make_scene(name, iif):
    """Scene folder, whether it is a generator scene (and its seed), and the subfolder of its candidates."""
    if name == "demo" or name.startswith("synth:"):
        seed = 0 if name == "demo" else int(name.split(":")[1])
        folder = os.path.join(cache_dir(), "scenes", "demo-seed%d-protocol" % seed)
        # synth_report.json is written last; truth/emitters.json since generator version 3
        if not all(os.path.exists(os.path.join(folder, f)) for f in ("synth_report.json", "truth/emitters.json")):
            capture([iif, "scene", "make", "--preset", "demo", "--seed", str(seed), "--out", folder, "--quiet"])
        return folder, seed, ""
    if name.startswith("cycles:"):
        room = name.split(":")[1]
        out = capture(["/usr/bin/python3", os.path.join(ROOT, "bench", "cycles", "family.py"), "build", room, "--iif", iif])
        return out.strip().splitlines()[-1], None, "train"
    raise SystemExit("unknown scene '%s' (demo, synth:SEED, cycles:ROOM)" % name)


def ensure_priors(scene, under, version, iif, options):
    """The prior version `version` of the scene, made with `iif scene priors ... options` unless it exists."""
    root = os.path.join(scene, under, "1_single_view_prediction", version)
    if os.path.exists(os.path.join(root, "prior_options.json")):
        return
    cmd = [iif, "scene", "priors", "--scene", scene, "--version", version] + options
    if under:
        cmd += ["--under", under]
    capture(cmd)


def bracketed(scene, folder, every=4, first=1, add=False):
    """The bracketed variant of `scene` in `folder` (bench/family/bracket.py; `add`: brackets as new
    views beside the normal ones), made once per source scene."""
    marker = os.path.join(folder, ".bracketed")
    made_from = scene if (every, first, add) == (4, 1, False) else "%s every=%d first=%d add=%s" % (scene, every, first, add)
    if not os.path.exists(marker) or open(marker).read() != made_from:
        import bracket  # numpy and OpenImageIO, only when asked for
        bracket.bracket(scene, folder, every, first, add=add)
        with open(marker, "w") as f:
            f.write(made_from)
    return folder


def view_count(scene):
    with open(os.path.join(scene, "train", "transforms.json")) as f:
        return len(json.load(f)["frames"])


def ceiling(scene, seed, iif, cache, out, log):
    report = os.path.join(out, "ceiling.json")
    if seed is not None:
        cmd = [iif, "run", os.path.join(ROOT, "graphs", "rerender_floor.json"), "--set", "scene=" + scene,
               "--set", "seed=%d" % seed]
        key = "floor.rgb_ldr_psnr"
    else:
        views = list(range(0, view_count(scene), EVAL_VIEW_STRIDE))
        cmd = [iif, "run", os.path.join(ROOT, "graphs", "rerender_ceiling.json"), "--set", "scene=" + scene,
               "--set", "views=" + json.dumps(views)]
        key = "ceiling.rgb_ldr_psnr"
    cmd += ["--cache", cache, "--out", os.path.join(out, "ceiling"), "--report", report, "--quiet"]
    if run(cmd, log) != 0:
        return None
    with open(report) as f:
        return json.load(f)["metrics"].get(key)


# The oracle variant of graphs/ablations/rerender_oracles.sweep.json that is a perfect
# reconstruction through our own evaluation: the field fused from ideal candidates (the true
# maps as every candidate), frozen, under the true emitters and the true response.
OWN_CEILING_VARIANT = "true response, true emitters, fused materials"


def own_ceiling(scene, under, iif, cache, out, log):
    """A Cycles room's re-render ceiling through our renderer (render_eval's rgb_ldr_psnr of a
    perfect reconstruction as our field, path tracer and BRDF can hold it); None if it failed."""
    ensure_priors(scene, under, "ideal", iif, ["--ideal", "--K", "16"])
    sweep_out = os.path.join(out, "own-ceiling")
    cmd = [iif, "sweep", os.path.join(ROOT, "graphs", "ablations", "rerender_oracles.sweep.json"),
           "--variant", OWN_CEILING_VARIANT, "--set", "scene=" + scene, "--set", "candidates.version=ideal",
           "--cache", cache, "--out", sweep_out]
    if run(cmd, log) != 0:
        return None
    with open(os.path.join(sweep_out, "results.json")) as f:
        variants = json.load(f)["variants"]
    return variants[0]["metrics"].get("render_eval.rgb_ldr_psnr") if variants else None


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--iif", default=os.path.join(ROOT, "build", "bin", "iif"))
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "family"))
    ap.add_argument("--rungs", default="medium", help="comma-separated: easy, medium, hard")
    ap.add_argument("--split", default="held-out", choices=["held-out", "tune", "all"])
    ap.add_argument("--scenes", default="", help="comma-separated scene names instead of the split")
    ap.add_argument("--threads", default="2")
    ap.add_argument("--inputs", default="ldr",
                    help="comma-separated: ldr (train/Image/*.png), hdr (train/ImageHDR/*.exr), ldr-bracket (the LDR "
                         "with every 4th view from view 1 six stops darker: bench/family/bracket.py), ldr-aeb (the "
                         "LDR plus, at every view's pose, a frame six stops darker: bracket.py --every 1 --first 0 --add)")
    ap.add_argument("--set-file", action="append", default=[],
                    help="a set file every main-graph run applies (a configuration under study; the default is none)")
    ap.add_argument("--graph", default=os.path.join(ROOT, "graphs", "iif.json"),
                    help="the graph every main run uses instead of graphs/iif.json (a variant under study, e.g. "
                         "graphs/ablations/iif_refined_poses.json: it must publish the same outputs)")
    ap.add_argument("--no-own-ceiling", dest="own_ceiling", action="store_false",
                    help="skip the Cycles rooms' ceiling through our renderer (an ideal-candidate fusion per room, ~6 min)")
    a = ap.parse_args()
    iif = os.path.abspath(a.iif)
    rungs = [r for r in a.rungs.split(",") if r]
    for r in rungs:
        if r not in RUNGS:
            raise SystemExit("--rungs: unknown rung '%s' (easy, medium, hard)" % r)
    inputs = [i for i in a.inputs.split(",") if i]
    for i in inputs:
        if i not in ("ldr", "hdr", "ldr-bracket", "ldr-aeb"):
            raise SystemExit("--inputs: unknown input '%s' (ldr, hdr, ldr-bracket, ldr-aeb)" % i)
    # One run per (input, rung); the table's rung column is the rung, plus " hdr" / " ldr-bracket".
    runs = [(i, r, r + ("" if i == "ldr" else " " + i)) for i in inputs for r in rungs]
    scenes = a.scenes.split(",") if a.scenes else {"held-out": HELD_OUT, "tune": TUNE, "all": TUNE + HELD_OUT}[a.split]
    os.makedirs(a.out, exist_ok=True)
    cache = os.path.join(a.out, "cache")
    rows = []
    with open(os.path.join(a.out, "protocol.log"), "a") as log:
        for name in scenes:
            scene, seed, under = make_scene(name, iif)
            tag = name.replace(":", "-")
            ceil = ceiling(scene, seed, iif, cache, os.path.join(a.out, tag), log)
            # Generator scenes' ceiling is already our renderer on the true scene; a Cycles
            # room's is Cycles against Cycles, so it gets ours beside it.
            own = ceil if seed is not None else (
                own_ceiling(scene, under, iif, cache, os.path.join(a.out, tag), log) if a.own_ceiling else None)
            for inp, rung, label in runs:
                ensure_priors(scene, under, rung, iif, ["--difficulty", rung])
                out = os.path.join(a.out, tag, label.replace(" ", "-"))
                report = os.path.join(out, "report.json")
                t0 = time.time()
                run_scene = scene
                if inp == "ldr-bracket":
                    run_scene = bracketed(scene, os.path.join(a.out, "scenes", tag + "-bracket"))
                elif inp == "ldr-aeb":
                    run_scene = bracketed(scene, os.path.join(a.out, "scenes", tag + "-aeb"), every=1, first=0, add=True)
                rc = run([iif, "run", os.path.abspath(a.graph), "--set", "scene=" + run_scene,
                          "--set", "candidates.version=" + rung, "--cache", cache, "--out", out, "--report", report,
                          "--threads", a.threads, "--quiet"] + (["--set", "scene.images=hdr"] if inp == "hdr" else []) +
                         sum([["--set-file", f] for f in a.set_file], []), log)
                row = {"scene": name, "split": "tune" if name in TUNE else "held-out", "rung": label, "folder": scene,
                       "status": "ok" if rc == 0 else "failed",
                       "wall_seconds": time.time() - t0, "ceiling": ceil, "own_ceiling": own}
                if os.path.exists(report):
                    with open(report) as f:
                        rep = json.load(f)
                    row["metrics"] = {k: rep["metrics"].get(k) for _, k, _ in COLUMNS}
                    row["compute_seconds"] = sum(n.get("compute_seconds", 0) for n in rep.get("nodes", []))
                    row["warnings"] = len(rep.get("warnings", []))
                rows.append(row)
                print("%-16s %-10s %s" % (name, label, row["status"]), flush=True)
    with open(os.path.join(a.out, "results.json"), "w") as f:
        json.dump(rows, f, indent=1)
    md = table(rows, [label for _, _, label in runs])
    with open(os.path.join(a.out, "results.md"), "w") as f:
        f.write(md)
    print(md)
    return 0 if all(r["status"] == "ok" for r in rows) else 1


def fmt(v, key):
    if v is None:
        return "–"
    if key.endswith("_factor"):
        return "%.2f" % v
    return ("%.4f" % v) if key.endswith("_l2") else ("%.3f" % v) if "iou" in key else ("%.2f" % v)


def table(rows, rungs):
    head = ["scene", "rung"] + [c for c, _, _ in COLUMNS] + ["ceiling", "ldr − ceiling", "own ceiling", "ldr − own",
                                                             "compute s", "status"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]

    def cells(r):
        m = r.get("metrics", {})
        ldr = m.get("render_eval.rgb_ldr_psnr")
        gap = (ldr - r["ceiling"]) if (ldr is not None and r.get("ceiling") is not None) else None
        own = (ldr - r["own_ceiling"]) if (ldr is not None and r.get("own_ceiling") is not None) else None
        return [fmt(m.get(k), k) for _, k, _ in COLUMNS] + [fmt(r.get("ceiling"), "psnr"), fmt(gap, "psnr"),
                                                             fmt(r.get("own_ceiling"), "psnr"), fmt(own, "psnr"),
                                                             "%.0f" % r.get("compute_seconds", 0), r["status"]]

    for r in rows:
        lines.append("| " + " | ".join([r["scene"], r["rung"]] + cells(r)) + " |")
    for split, rung in [(sp, ru) for sp in ("held-out", "tune") for ru in rungs]:
        rs = [r for r in rows if r["rung"] == rung and r.get("split", "held-out") == split and "metrics" in r]
        if not rs:
            continue
        mean, worst = [], []
        for _, k, higher in COLUMNS:
            vals = [r["metrics"][k] for r in rs if r["metrics"].get(k) is not None]
            mean.append(fmt(sum(vals) / len(vals), k) if vals else "–")
            worst.append(fmt((min if higher else max)(vals), k) if vals else "–")
        def gaps(ceiling_key):
            return [r["metrics"]["render_eval.rgb_ldr_psnr"] - r[ceiling_key] for r in rs
                    if r["metrics"].get("render_eval.rgb_ldr_psnr") is not None and r.get(ceiling_key) is not None]

        g, o = gaps("ceiling"), gaps("own_ceiling")
        agg = lambda v, f: fmt(f(v), "psnr") if v else "–"  # noqa: E731
        mean_of = lambda v: sum(v) / len(v)  # noqa: E731
        lines.append("| **mean, %s** | %s | %s | | %s | | %s | | |" % (split, rung, " | ".join(mean), agg(g, mean_of), agg(o, mean_of)))
        lines.append("| **worst, %s** | %s | %s | | %s | | %s | | |" % (split, rung, " | ".join(worst), agg(g, min), agg(o, min)))
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())
