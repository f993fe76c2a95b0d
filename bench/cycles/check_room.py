"""Checks a built room (family.py check DIR; family.py build runs it too).

1. Layout: every view has its LDR, HDR, truth and IndexMA files; exposure.npy / crf.npy shapes; the
   candidates (K = 16 per view under train/1_single_view_prediction/simulated/) when written.
2. Our loader: `iif run bench/cycles/load_check.json --set scene=DIR` loads the scene with
   scene.load_fipt (defaults, as graphs/fusion.json does) and the candidates with
   fusion.import_candidates; the views and objects it reports must equal the room's, and the
   candidate bytes views x 16 x W x H x 5 (albedo RGB, roughness, metallic).
3. Ground truth: albedo, roughness, metallic in [0, 1]; IndexMA integral, within the OBJ's `o`
   groups, equal to object_ids.txt; every emitter is in Emit in some view, except one the room
   marks `expect: hidden` (then in none), and one marked `expect: grazing` is seen only at angles
   to its surface below GRAZING_MAX_DEG.
4. Cameras: the pixel-centre rays of the file's cameras (transforms.json read as the loader reads
   it: f = W / 2 / tan(camera_angle_x / 2), ray (-(u - W/2)/f, -(v - H/2)/f, 1)) cast into scene.obj
   (numpy Moller-Trumbore, independent of Blender and of our ray tracer) hit the object IndexMA
   names at >= 99 % of the pixels (a sub-sample of at most 4096 per view).
"""
import json
import math
import os
import subprocess
import sys
import tempfile

import numpy as np
import OpenImageIO as oiio

HERE = os.path.dirname(os.path.abspath(__file__))
GRAZING_MAX_DEG = 30.0
MIN_ID_AGREEMENT = 0.99


class Failure(Exception):
    pass


def read(path, channels=3):
    if not os.path.exists(path):
        raise Failure("%s: missing" % path)
    buf = oiio.ImageBuf(path)
    px = buf.get_pixels(oiio.FLOAT)
    if px is None or buf.has_error:
        raise Failure("%s: %s" % (path, buf.geterror()))
    return px[..., :channels]


def load_obj(path):
    verts, tris, obj_of_tri, names = [], [], [], []
    with open(path) as f:
        for line in f:
            p = line.split()
            if not p:
                continue
            if p[0] == "o":
                names.append(p[1])
            elif p[0] == "v":
                verts.append([float(x) for x in p[1:4]])
            elif p[0] == "f":
                tris.append([int(x.split("/")[0]) - 1 for x in p[1:4]])
                obj_of_tri.append(len(names) - 1)
    return np.array(verts), np.array(tris), np.array(obj_of_tri), names


def cast(origin, dirs, v0, e1, e2):
    """Nearest-hit triangle per ray (-1 = none), Moller-Trumbore over all triangles, in ray chunks."""
    hit = np.full(len(dirs), -1, dtype=np.int64)
    for s in range(0, len(dirs), 256):
        d = dirs[s:s + 256, None, :]
        p = np.cross(d, e2[None])
        det = np.einsum("rtk,tk->rt", p, e1)
        ok = np.abs(det) > 1e-12
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        tv = origin - v0
        u = np.einsum("rtk,tk->rt", p, tv) * inv
        q = np.cross(tv, e1)
        v = np.einsum("rk,tk->rt", d[:, 0, :], q) * inv
        t = np.einsum("tk,tk->t", e2, q)[None, :] * inv
        valid = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 1e-6)
        t = np.where(valid, t, np.inf)
        best = np.argmin(t, axis=1)
        hit[s:s + 256] = np.where(np.isfinite(t[np.arange(len(best)), best]), best, -1)
    return hit


def check_layout_and_truth(d, rep, log):
    t = os.path.join(d, "train")
    with open(os.path.join(t, "transforms.json")) as f:
        tr = json.load(f)
    n, n_obj = len(tr["frames"]), rep["objects"]
    if n != rep["views"]:
        raise Failure("transforms.json has %d frames, the room %d views" % (n, rep["views"]))
    exp = np.load(os.path.join(t, "Image", "cam", "exposure.npy"))
    crf = np.load(os.path.join(t, "Image", "cam", "crf.npy"))
    if exp.shape != (n,) or not np.all(exp > 0):
        raise Failure("exposure.npy: shape %s, expected (%d,) positive" % (exp.shape, n))
    if crf.shape != (3, 1024) or np.any(np.diff(crf, axis=1) < 0) or abs(crf[:, 0]).max() > 1e-6 or abs(crf[:, -1] - 1).max() > 1e-5:
        raise Failure("crf.npy: expected a monotone (3, 1024) table from 0 to 1")
    with open(os.path.join(t, "IndexMA", "object_ids.txt")) as f:
        lines = f.read().splitlines()
    emit_seen = {e["object"]: 0 for e in rep["emitters"]}
    for v in range(n):
        name = "%03d_0001" % v
        ldr = read(os.path.join(t, "Image", name + ".png"))
        hdr = read(os.path.join(t, "ImageHDR", name + ".exr"))
        if ldr.shape != hdr.shape or ldr.shape[:2] != (rep["height"], rep["width"]):
            raise Failure("%s: LDR %s / HDR %s, expected %dx%d" % (name, ldr.shape, hdr.shape, rep["width"], rep["height"]))
        for folder in ("BaseCol", "Roughness", "Metallic"):
            a = read(os.path.join(t, folder, name + ".exr"))
            if a.shape[:2] != ldr.shape[:2] or a.min() < 0 or a.max() > 1:
                raise Failure("%s/%s: outside [0, 1] or wrong size" % (folder, name))
        emit = read(os.path.join(t, "Emit", name + ".exr"))
        ids_f = read(os.path.join(t, "IndexMA", name + ".exr"), 1)[..., 0]
        ids = np.round(ids_f).astype(np.int64)
        if np.abs(ids - ids_f).max() > 1e-3 or ids.min() < -1 or ids.max() >= n_obj:
            raise Failure("IndexMA/%s: ids not integral or outside [-1, %d)" % (name, n_obj))
        listed = sorted(int(x) for x in lines[v].split()) if v < len(lines) else None
        if listed != sorted(set(int(i) for i in ids.ravel() if i >= 0)):
            raise Failure("IndexMA/object_ids.txt line %d disagrees with the map" % (v + 1))
        for e in emit_seen:
            emit_seen[e] += int(((ids == e) & (emit.max(axis=-1) > 0)).any())
    for e in rep["emitters"]:
        seen, expect = emit_seen[e["object"]], e.get("expect")
        if expect == "hidden" and seen:
            raise Failure("emitter %s should be seen by no view, but %d views see it" % (e["name"], seen))
        if expect != "hidden" and not seen:
            raise Failure("emitter %s is in no view's Emit" % e["name"])
        if expect == "grazing" and e["view_angle_to_surface_deg"]["max"] > GRAZING_MAX_DEG:
            raise Failure("emitter %s is seen at up to %.1f deg, more than grazing (%g deg)" % (
                e["name"], e["view_angle_to_surface_deg"]["max"], GRAZING_MAX_DEG))
    log("  truth ok: %d views, %d objects, emitters seen by %s" % (
        n, n_obj, ", ".join("%s %d" % (e["name"], emit_seen[e["object"]]) for e in rep["emitters"])))
    return tr


def check_cameras(d, tr, rep, log):
    verts, tris, obj_of_tri, names = load_obj(os.path.join(d, "scene.obj"))
    if names != rep["object_names"]:
        raise Failure("scene.obj groups %s differ from the room's objects" % names)
    v0 = verts[tris[:, 0]]
    e1, e2 = verts[tris[:, 1]] - v0, verts[tris[:, 2]] - v0
    W, H = rep["width"], rep["height"]
    f = 0.5 * W / math.tan(0.5 * tr["camera_angle_x"])
    stride = max(1, int(math.ceil(math.sqrt(W * H / 4096.0))))
    ys, xs = np.mgrid[0:H:stride, 0:W:stride]
    agree = total = 0
    for v, fr in enumerate(tr["frames"]):
        m = np.array(fr["transform_matrix"], dtype=np.float64)
        dc = np.stack([-(xs + 0.5 - W / 2) / f, -(ys + 0.5 - H / 2) / f, np.ones_like(xs, dtype=np.float64)], -1).reshape(-1, 3)
        dw = dc @ m[:3, :3].T
        dw /= np.linalg.norm(dw, axis=1, keepdims=True)
        tri = cast(m[:3, 3], dw, v0, e1, e2)
        hit_obj = np.where(tri >= 0, obj_of_tri[np.maximum(tri, 0)], -1)
        ids = np.round(read(os.path.join(d, "train", "IndexMA", "%03d_0001.exr" % v), 1)[..., 0]).astype(np.int64)
        agree += int((ids[ys, xs].ravel() == hit_obj).sum())
        total += hit_obj.size
    frac = agree / total
    if frac < MIN_ID_AGREEMENT:
        raise Failure("cameras: only %.2f %% of the pixel-centre rays hit the object IndexMA names" % (100 * frac))
    log("  cameras ok: %.2f %% of %d pixel-centre rays hit the IndexMA object" % (100 * frac, total))
    return frac


def check_loader(d, iif, rep, log):
    cand = os.path.join(d, "train", "1_single_view_prediction", "simulated")
    graph = os.path.join(HERE, "load_check.json")
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [iif, "run", graph, "--set", "scene=" + d, "--cache", os.path.join(tmp, "cache"),
               "--out", os.path.join(tmp, "out"), "--report", os.path.join(tmp, "r.json")]
        if not os.path.isdir(cand):
            raise Failure("%s: no candidates (write them with iif scene priors --under train)" % cand)
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            raise Failure("%s failed:\n%s" % (" ".join(cmd), (r.stderr + r.stdout)[-3000:]))
        with open(os.path.join(tmp, "r.json")) as f:
            report = json.load(f)
    m = report["metrics"]
    views, objects = m.get("scene.views"), m.get("scene.objects")
    if views != rep["views"] or objects != rep["objects"]:
        raise Failure("our loader read %s views / %s objects, the room has %d / %d" % (views, objects, rep["views"],
                                                                                    rep["objects"]))
    # K = 16 candidates per view, albedo RGB + roughness + metallic, one byte each
    expected = rep["views"] * 16 * rep["width"] * rep["height"] * 5
    if m.get("candidates.bytes") != expected:
        raise Failure("fusion.import_candidates read %s candidate bytes, expected %d" % (m.get("candidates.bytes"), expected))
    for w in report.get("warnings", []):
        log("  loader warning: %s" % w)
    log("  loader ok: scene.load_fipt read %d views, %d objects, %d triangles; K = 16 candidates per view" % (
        views, objects, m.get("scene.triangles", -1)))
    return m


def main_check(d, iif, log):
    try:
        with open(os.path.join(d, "cycles_report.json")) as f:
            rep = json.load(f)
        with open(os.path.join(d, "room.json")) as f:
            spec = json.load(f)
        expect = {o["name"]: o.get("expect") for o in spec["objects"]}
        for e in rep["emitters"]:
            e["expect"] = expect.get(e["name"])
        tr = check_layout_and_truth(d, rep, log)
        check_cameras(d, tr, rep, log)
        if iif:
            check_loader(d, iif, rep, log)
    except (Failure, OSError, KeyError, ValueError) as e:
        log("check %s: FAILED: %s" % (d, e))
        return 1
    log("check %s: ok" % d)
    return 0


if __name__ == "__main__":
    sys.exit(main_check(sys.argv[1], sys.argv[2] if len(sys.argv) > 2 else None, lambda m: print(m, file=sys.stderr)))
