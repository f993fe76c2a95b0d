#!/usr/bin/env python3
"""The example plugin's domain node through the iif program (ctest plugin.example_out_of_tree).

  plugin_domain_check.py --iif IIF --plugin iif_example.so --source REPO --work DIR

1. Every entry of nodes/domain_sdk.json's "symbols" matches a symbol that iif exports (nm -D):
   the list says what a plugin can resolve, so an entry that matches nothing is a stale promise.
2. A tiny synthetic scene, then plugins/example/albedo_tint.json twice with one disk cache:
   - run 1: every node runs; example.albedo_tint's metrics read the scene (hits > 0) and its
     after = before * factor; export.json of the tinted field = export.json of the input * factor,
     per object and channel;
   - run 2 changes only the consumers' parameter: example.albedo_tint is served from the disk
     cache, so its MaterialField of kind example.tinted was deserialised by the plugin's loader,
     and the consumers that read it give the same ratios.
3. plugins/example/emitter_power.json twice with one disk cache, on the same scene:
   - run 1: every node runs; example.emitter_power's power per object equals the sum, per object,
     of radiance * 2 pi * area over the emitters that the built-in export.json writes of its input
     (all.json), and its order and `kept` flags are the KEEP strongest (luminance); its EmitterSet,
     exported by the built-in export.json (kept.json), holds exactly all.json's emitters of those
     objects, in their order;
   - run 2 changes only the consumers' parameter: example.emitter_power is served from the disk
     cache (its EmitterSet deserialised by the program's loader), and kept.json is run 1's.
"""
import argparse
import fnmatch
import json
import math
import os
import shutil
import subprocess
import sys

FACTOR = [0.5, 0.75, 1.0]
KEEP = 2  # of the synthetic room's three emitting objects (two ceiling panels, a lamp shade)


def fail(message):
    print(f"plugin_domain_check: {message}")
    sys.exit(1)


def close(a, b, rel=1e-4, abs_=1e-6):
    return abs(a - b) <= abs_ + rel * abs(b)


def check_exports(iif, source):
    with open(os.path.join(source, "nodes", "domain_sdk.json")) as f:
        patterns = json.load(f)["symbols"]
    nm = subprocess.run(["nm", "-DC", "--defined-only", iif], check=True, capture_output=True, text=True).stdout
    names = [line.split(" ", 2)[2] for line in nm.splitlines() if line.count(" ") >= 2]
    for p in patterns:
        if not any(fnmatch.fnmatchcase(n, p) for n in names):
            fail(f"nodes/domain_sdk.json lists '{p}', but {iif} exports no symbol matching it (nm -DC --defined-only)")
    print(f"iif exports every entry of nodes/domain_sdk.json ({len(patterns)} patterns)")


def run(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        fail(f"failed ({r.returncode}): {' '.join(cmd)}\n{r.stdout}\n{r.stderr}")


def load(path):
    with open(path) as f:
        return json.load(f)


def check_ratios(out, label):
    plain, tinted = load(os.path.join(out, "plain.json")), load(os.path.join(out, "tinted.json"))
    for p, t in zip(plain["objects"], tinted["objects"]):
        for c in range(3):
            want = min(1.0, p["albedo_mean"][c] * FACTOR[c])
            if not close(t["albedo_mean"][c], want):
                fail(f"{label}: object {p['name']} channel {c}: tinted albedo {t['albedo_mean'][c]}, expected {want}")
        if not close(t["roughness_mean"], p["roughness_mean"]):
            fail(f"{label}: object {p['name']}: the tint changed roughness")
    print(f"{label}: tinted albedo = input albedo * {FACTOR} for all {len(plain['objects'])} objects")


def statuses(report):
    return {n["id"]: n["status"] for n in load(report)["nodes"]}


def luminance(c):
    return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]


def check_emitter_power(out, label):
    """power.json against all.json (the built-in export of the input emitters), kept.json
    against the strongest KEEP objects of all.json. Returns kept.json's emitters."""
    power, all_, kept = (load(os.path.join(out, f"{n}.json")) for n in ("power", "all", "kept"))
    names = [o["name"] for o in all_["objects"]]
    want = {}  # object -> [triangles, area, power rgb], from the built-in export
    for e in all_["emitters"]:
        w = want.setdefault(e["object"], [0, 0.0, [0.0, 0.0, 0.0]])
        w[0] += 1
        w[1] += e["area"]
        for c in range(3):
            w[2][c] += e["radiance"][c] * 2 * math.pi * e["area"]
    rows = power["objects"]
    if sorted(r["object"] for r in rows) != sorted(want):
        fail(f"{label}: power.json has objects {[r['object'] for r in rows]}, all.json's emitters {sorted(want)}")
    if len(want) <= KEEP:
        fail(f"{label}: the scene has {len(want)} emitting objects; the check needs more than keep = {KEEP}")
    for r in rows:
        n, area, p = want[r["object"]]
        if r["triangles"] != n or not close(r["area"], area) or r["name"] != names[r["object"]]:
            fail(f"{label}: object {r['object']}: {r['triangles']} triangles, area {r['area']}, name {r['name']}; "
                 f"all.json: {n}, {area}, {names[r['object']]}")
        if not all(close(r["power"][c], p[c]) for c in range(3)):
            fail(f"{label}: object {r['name']}: power {r['power']}, all.json's emitters sum to {p}")
    # Strongest first; objects of equal power (the two ceiling panels) may come in either order,
    # so the order is checked up to rounding, and the kept ones must be clearly the strongest.
    lum = [luminance(want[r["object"]][2]) for r in rows]
    if any(lum[i + 1] > lum[i] * (1 + 1e-4) for i in range(len(lum) - 1)):
        fail(f"{label}: power.json's order {[r['object'] for r in rows]} is not strongest first: luminance {lum}")
    if [r["kept"] for r in rows] != [i < KEEP for i in range(len(rows))]:
        fail(f"{label}: kept flags {[r['kept'] for r in rows]}, expected the first {KEEP}")
    if not min(lum[:KEEP]) > max(lum[KEEP:]) * 1.01:
        fail(f"{label}: the {KEEP} strongest objects are not clearly stronger than the rest: luminance {lum}")
    total = [sum(want[o][2][c] for o in want) for c in range(3)]
    if not all(close(power["total"][c], total[c]) for c in range(3)):
        fail(f"{label}: total power {power['total']}, expected {total}")
    kept_objects = {r["object"] for r in rows[:KEEP]}
    expected = [e for e in all_["emitters"] if e["object"] in kept_objects]
    if kept["emitters"] != expected:
        fail(f"{label}: kept.json has {len(kept['emitters'])} emitters, expected all.json's {len(expected)} "
             f"of objects {sorted(kept_objects)}")
    listed = ", ".join(f"{r['name']} {luminance(r['power']):.2f} W" for r in rows)
    print(f"{label}: power per object = all.json's emitters summed per object ({listed}); "
          f"kept.json: the {len(expected)} emitters of the {KEEP} strongest")
    return kept["emitters"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--iif", required=True)
    ap.add_argument("--plugin", required=True)
    ap.add_argument("--source", required=True)
    ap.add_argument("--work", required=True)
    a = ap.parse_args()
    check_exports(a.iif, a.source)

    shutil.rmtree(a.work, ignore_errors=True)
    scene = os.path.join(a.work, "scene")
    run([a.iif, "scene", "make", "--preset", "tiny", "--K", "2", "--out", scene, "--quiet"])
    graph = os.path.join(a.source, "plugins", "example", "albedo_tint.json")
    for i, samples in ((1, 4096), (2, 2048)):
        run([a.iif, "run", graph, "--plugin", a.plugin, "--set", f"scene={scene}", "--set", f"samples={samples}",
             "--set", f"factor={json.dumps(FACTOR)}", "--cache", os.path.join(a.work, "cache"),
             "--out", os.path.join(a.work, f"out{i}"), "--report", os.path.join(a.work, f"report{i}.json"), "--quiet"])

    s1 = statuses(os.path.join(a.work, "report1.json"))
    if any(st != "ran" for st in s1.values()):
        fail(f"run 1: expected every node to run, got {s1}")
    m = load(os.path.join(a.work, "report1.json"))["metrics"]
    if m.get("tint.hits", 0) <= 0:
        fail(f"run 1: example.albedo_tint saw no surface in view 0 (tint.hits = {m.get('tint.hits')})")
    for c, ch in enumerate("rgb"):
        before, after = m[f"tint.albedo_before_{ch}"], m[f"tint.albedo_after_{ch}"]
        if not close(after, min(1.0, before) * FACTOR[c]):
            fail(f"run 1: tint.albedo_after_{ch} = {after}, expected {before} * {FACTOR[c]}")
    print(f"run 1: every node ran; example.albedo_tint read view 0 ({int(m['tint.hits'])} hits), "
          f"albedo_before_r {m['tint.albedo_before_r']:.4f} -> after {m['tint.albedo_after_r']:.4f}")
    check_ratios(os.path.join(a.work, "out1"), "run 1")

    s2 = statuses(os.path.join(a.work, "report2.json"))
    want = {"tint": "cached", "plain": "ran", "tinted": "ran"}
    if any(s2.get(k) != v for k, v in want.items()):
        fail(f"run 2: expected {want}, got {s2}")
    check_ratios(os.path.join(a.work, "out2"), "run 2 (example.tinted loaded from the disk cache)")

    graph = os.path.join(a.source, "plugins", "example", "emitter_power.json")
    for i, samples in ((1, 4096), (2, 2048)):
        run([a.iif, "run", graph, "--plugin", a.plugin, "--set", f"scene={scene}", "--set", f"samples={samples}",
             "--set", f"keep={KEEP}", "--cache", os.path.join(a.work, "cache"),
             "--out", os.path.join(a.work, f"power_out{i}"), "--report", os.path.join(a.work, f"power_report{i}.json"),
             "--quiet"])
    s1 = statuses(os.path.join(a.work, "power_report1.json"))
    want = {"lights": "ran", "power": "ran", "all": "ran", "kept": "ran"}
    if any(s1.get(k) != v for k, v in want.items()):
        fail(f"emitter_power run 1: expected {want}, got {s1}")
    m = load(os.path.join(a.work, "power_report1.json"))["metrics"]
    kept1 = check_emitter_power(os.path.join(a.work, "power_out1"), "emitter_power run 1")
    if m.get("power.objects") != 3 or not 0 < m.get("power.power_kept", 0) < 1:
        fail(f"emitter_power run 1: metrics objects {m.get('power.objects')}, power_kept {m.get('power.power_kept')}")
    s2 = statuses(os.path.join(a.work, "power_report2.json"))
    want = {"power": "cached", "all": "ran", "kept": "ran"}
    if any(s2.get(k) != v for k, v in want.items()):
        fail(f"emitter_power run 2: expected {want}, got {s2}")
    kept2 = check_emitter_power(os.path.join(a.work, "power_out2"), "emitter_power run 2 (its EmitterSet from the disk cache)")
    if kept2 != kept1:
        fail("emitter_power run 2: kept.json's emitters differ from run 1's")
    return 0


if __name__ == "__main__":
    sys.exit(main())
