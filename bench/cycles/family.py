#!/usr/bin/python3
"""The Cycles benchmark family: build rooms (cached by content), check them, summarise them.

    /usr/bin/python3 bench/cycles/family.py list
    /usr/bin/python3 bench/cycles/family.py build ROOM [--set spp=64 ...] [--iif build/bin/iif]  -> prints the scene folder
    /usr/bin/python3 bench/cycles/family.py all [--iif build/bin/iif] [--table FILE.md]        -> the whole family
    /usr/bin/python3 bench/cycles/family.py check DIR [--iif build/bin/iif]

A room is rendered by Blender (make_room.py, `nice`d), converted to the IIF layout (to_iif.py),
given K = 16 simulated candidates by `iif scene priors --under train` (the published layout,
<scene>/train/1_single_view_prediction/simulated/), and checked (check_room.py). The folder is
<cache>/<room>-<key>, key = SHA-256 of this folder's *.py files, the resolved room spec (cameras
included) and the Blender version, so a second build is instant and any script or parameter edit
renders anew. <cache> = $IIF_CYCLES_CACHE, else $XDG_CACHE_HOME/iif/cycles, else ~/.cache/iif/cycles.
Exit codes: 0 ok, 1 failure, 77 blender is not installed (ctest's SKIP_RETURN_CODE).
"""
import argparse
import glob
import hashlib
import json
import os
import shutil
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import rooms  # noqa: E402

SKIP = 77
PRIOR_VERSION = "simulated"


def cache_root():
    if os.environ.get("IIF_CYCLES_CACHE"):
        return os.environ["IIF_CYCLES_CACHE"]
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "iif", "cycles")


def blender_version():
    exe = shutil.which("blender")
    if not exe:
        return None
    out = subprocess.run([exe, "--version"], capture_output=True, text=True).stdout
    return out.splitlines()[0].strip() if out else "unknown"


def room_key(spec, version):
    h = hashlib.sha256()
    for path in sorted(glob.glob(os.path.join(HERE, "*.py"))):
        if os.path.basename(path) in ("family.py", "check_room.py"):
            continue  # they do not change what is rendered
        h.update(os.path.basename(path).encode() + b"\0")
        with open(path, "rb") as f:
            h.update(f.read())
    h.update(json.dumps(spec, sort_keys=True).encode())
    h.update(version.encode())
    return h.hexdigest()[:16]


def parse_sets(items):
    out = {}
    for kv in items or []:
        if "=" not in kv:
            raise SystemExit("--set: expected NAME=VALUE, got '%s'" % kv)
        k, v = kv.split("=", 1)
        out[k] = v
    return out


def render(spec, final, threads, log):
    tmp = "%s.tmp-%d" % (final, os.getpid())
    shutil.rmtree(tmp, ignore_errors=True)
    os.makedirs(tmp)
    with open(os.path.join(tmp, "room.json"), "w") as f:
        json.dump(spec, f, indent=1)
    t0 = time.time()
    cmd = ["nice", "-n", "10", "blender", "-b", "--factory-startup", "-P", os.path.join(HERE, "make_room.py"), "--",
           "--spec", os.path.join(tmp, "room.json"), "--out", tmp, "--threads", str(threads)]
    with open(os.path.join(tmp, "blender.log"), "w") as lf:
        p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        for line in p.stdout:
            lf.write(line)
            if line.startswith("CYCLES_VIEW") or "Error" in line:
                log("  %s: %s" % (spec["name"], line.strip()))
        rc = p.wait()
    if rc != 0 or not os.path.exists(os.path.join(tmp, "raw", "render.json")):
        raise RuntimeError("blender failed (exit %d); log: %s" % (rc, os.path.join(tmp, "blender.log")))
    wall = time.time() - t0
    r = subprocess.run([sys.executable, os.path.join(HERE, "to_iif.py"), "--room", tmp], capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError("to_iif failed: " + r.stderr.strip())
    with open(os.path.join(tmp, "cycles_report.json")) as f:
        rep = json.load(f)
    rep["blender_wall_seconds"] = wall
    with open(os.path.join(tmp, "cycles_report.json"), "w") as f:
        json.dump(rep, f, indent=1)
    for f in glob.glob(os.path.join(tmp, "raw", "*.exr")):
        os.remove(f)  # converted; raw/render.json and blender.log stay
    if os.path.exists(final):
        shutil.rmtree(final)
    os.rename(tmp, final)


def write_priors(iif, scene, seed, log):
    cmd = [iif, "scene", "priors", "--scene", scene, "--version", PRIOR_VERSION, "--under", "train", "--K", "16",
           "--seed", str(seed), "--quiet"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError("%s failed: %s" % (" ".join(cmd), (r.stderr or r.stdout).strip()))
    log("  " + r.stdout.strip())


def build(name, sets, iif, threads, force=False, repriors=False, log=print):
    version = blender_version()
    if version is None:
        raise FileNotFoundError("blender is not installed (apt-get install --no-install-recommends blender)")
    spec = rooms.resolve(name, sets)
    final = os.path.join(cache_root(), "%s-%s" % (name, room_key(spec, version)))
    if force or not os.path.exists(os.path.join(final, "cycles_report.json")):
        log("rendering %s (%d views %dx%d, %d spp) into %s" % (name, len(spec["cameras"]), spec["render"]["width"],
                                                             spec["render"]["height"], spec["render"]["spp"], final))
        os.makedirs(cache_root(), exist_ok=True)
        render(spec, final, threads, log)
    else:
        log("cached: %s" % final)
    cand = os.path.join(final, "train", "1_single_view_prediction", PRIOR_VERSION, "prior_options.json")
    if iif and (repriors or not os.path.exists(cand)):
        write_priors(iif, final, rooms.PRIOR_SEED[name], log)
    return final


def summary_table(dirs):
    rows = ["| room | split | objects | triangles | views | W x H | spp | bounces | render s (total) | s / view | "
            "emitters (views seeing each) |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for d in dirs:
        with open(os.path.join(d, "cycles_report.json")) as f:
            r = json.load(f)
        em = ", ".join("%s %d" % (e["name"], e["views_seen"]) for e in r["emitters"])
        rows.append("| %s | %s | %d | %d | %d | %dx%d | %d | %d | %.0f | %.1f | %s |" % (
            r["room"], r["split"], r["objects"], r["triangles"], r["views"], r["width"], r["height"], r["spp"],
            r["max_bounces"], r["render_seconds_total"], r["render_seconds_per_view"], em))
    return "\n".join(rows) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    sub.add_parser("list")
    for c in ("build", "all"):
        s = sub.add_parser(c)
        if c == "build":
            s.add_argument("room")
        s.add_argument("--set", action="append", help="render setting NAME=VALUE (width, height, spp, views, max_bounces)")
        s.add_argument("--iif", default=os.path.join(HERE, "..", "..", "build", "bin", "iif"),
                       help="the iif binary that writes the candidates ('' to skip them)")
        s.add_argument("--threads", type=int, default=2)
        s.add_argument("--force", action="store_true", help="render again even when cached")
        s.add_argument("--repriors", action="store_true", help="rewrite the candidates (after a simulator change)")
        s.add_argument("--no-check", action="store_true")
        s.add_argument("--table", help="(all) write the summary table (markdown) here")
    s = sub.add_parser("check")
    s.add_argument("dir")
    s.add_argument("--iif", default=os.path.join(HERE, "..", "..", "build", "bin", "iif"))
    a = ap.parse_args()
    log = lambda m: print(m, file=sys.stderr, flush=True)  # noqa: E731
    if a.cmd == "list":
        for n in rooms.ROOMS:
            print("%-8s %s" % (n, rooms.SPLIT[n]))
        return 0
    import check_room
    if a.cmd == "check":
        return check_room.main_check(a.dir, a.iif or None, log)
    if blender_version() is None:
        log("family: blender is not installed (apt-get install --no-install-recommends blender); skipping")
        return SKIP
    iif = os.path.abspath(a.iif) if a.iif else None
    if iif and not os.path.exists(iif):
        log("family: %s does not exist (build the `iif` target, or pass --iif '')" % iif)
        return 1
    names = [a.room] if a.cmd == "build" else rooms.FAMILY
    dirs = []
    try:
        for n in names:
            d = build(n, parse_sets(a.set), iif, a.threads, a.force, a.repriors, log)
            if not a.no_check and check_room.main_check(d, iif, log) != 0:
                return 1
            dirs.append(d)
    except (RuntimeError, KeyError, FileNotFoundError) as e:
        log("family: %s" % e)
        return 1
    if a.cmd == "all":
        t = summary_table(dirs)
        if a.table:
            with open(a.table, "w") as f:
                f.write(t)
        log(t)
    for d in dirs:
        print(d)
    return 0


if __name__ == "__main__":
    sys.exit(main())
