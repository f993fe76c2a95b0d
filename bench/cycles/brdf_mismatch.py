#!/usr/bin/python3
"""Cycles' Principled BSDF vs our GGX model on one room: how far apart are the two renders of the
same true scene? (docs/benchmark-family.md, "BRDF mismatch".)

    /usr/bin/python3 bench/cycles/brdf_mismatch.py ROOM --render build/bench/cycles_room_render
        [--iif build/bin/iif] [--views 0,6,12,18] [--spp 256] [--threads 2] [--json OUT.json]

Builds ROOM with constant materials (family.py build ROOM --set flat_materials=1, cached), renders
the listed views with our path tracer from those materials twice (seeds 1 and 2: our own noise
level) at the room's spp and depth (Cycles' max_bounces + 1), and compares with Cycles' HDR:
  - rel_mean: mean(ours) / mean(Cycles) - 1 over the views (an energy bias);
  - hdr_rmse_ours_cycles vs hdr_rmse_seed1_seed2 (equal when the two renderers converge to the
    same image, larger by the bias);
  - ldr_psnr: PSNR of the 8-bit LDR images through the room's response and exposure (what
    rgb_ldr_psnr measures), ours vs Cycles' LDR input, beside ours vs ours (the noise ceiling);
  - the same split into diffuse-only objects (metallic 0, roughness >= 0.5) and the rest by the
    pixel-centre object id.
"""
import argparse
import json
import os
import subprocess
import sys

import numpy as np
import OpenImageIO as oiio

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import to_iif  # noqa: E402


def read(path):
    return oiio.ImageBuf(path).get_pixels(oiio.FLOAT)[..., :3].astype(np.float64)


def psnr(a, b):
    mse = np.mean((a - b) ** 2)
    return float(10 * np.log10(1.0 / mse)) if mse > 0 else float("inf")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("room")
    ap.add_argument("--render", required=True, help="the cycles_room_render binary")
    ap.add_argument("--iif", default="")
    ap.add_argument("--views", default="0,6,12,18")
    ap.add_argument("--spp", type=int, default=0, help="our spp (0: the room's)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--json")
    a = ap.parse_args()
    r = subprocess.run([sys.executable, os.path.join(HERE, "family.py"), "build", a.room, "--set", "flat_materials=1",
                        "--iif", a.iif], stdout=subprocess.PIPE, text=True)
    if r.returncode != 0:
        return r.returncode
    scene = r.stdout.strip().splitlines()[-1]
    with open(os.path.join(scene, "room.json")) as f:
        spec = json.load(f)
    with open(os.path.join(scene, "raw", "materials.json")) as f:
        mats = json.load(f)["objects"]
    spp = a.spp or spec["render"]["spp"]
    depth = spec["render"]["max_bounces"] + 1
    outs = {}
    for seed in (1, 2):
        out = os.path.join(scene, "iif_render", "seed%d" % seed)
        cmd = [a.render, "--scene", scene, "--out", out, "--views", a.views, "--spp", str(spp), "--depth", str(depth),
               "--seed", str(seed), "--threads", str(a.threads)]
        subprocess.run(["nice", "-n", "10"] + cmd, check=True, stdout=subprocess.DEVNULL)
        outs[seed] = out
    table = to_iif.crf_table(spec["crf"]["k"], spec["crf"]["p"])
    exposure = np.load(os.path.join(scene, "train", "Image", "cam", "exposure.npy"))
    diffuse = np.array([m["metallic"] == 0 and m["roughness"] >= 0.5 for m in mats])
    acc = {k: [] for k in ("rel_mean", "rmse_oc", "rmse_ss", "psnr_oc", "psnr_ss", "psnr_oc_diffuse", "psnr_oc_rest",
                           "psnr_ss_diffuse", "psnr_ss_rest")}
    per_view = []
    for v in [int(x) for x in a.views.split(",")]:
        name = "%03d_0001" % v
        cyc = read(os.path.join(scene, "train", "ImageHDR", name + ".exr"))
        o1, o2 = read(os.path.join(outs[1], name + ".exr")), read(os.path.join(outs[2], name + ".exr"))
        ids = np.round(read(os.path.join(scene, "train", "IndexMA", name + ".exr"))[..., 0]).astype(int)
        ldr = lambda x: np.floor(to_iif.apply_crf(table, exposure[v] * x) * 255 + 0.5) / 255  # noqa: E731
        l_c, l_1, l_2 = ldr(cyc), ldr(o1), ldr(o2)
        dmask = diffuse[np.maximum(ids, 0)] & (ids >= 0)
        row = {"view": name, "rel_mean": float(o1.mean() / cyc.mean() - 1),
               "rmse_oc": float(np.sqrt(np.mean((o1 - cyc) ** 2))), "rmse_ss": float(np.sqrt(np.mean((o1 - o2) ** 2))),
               "psnr_oc": psnr(l_1, l_c), "psnr_ss": psnr(l_1, l_2),
               "psnr_oc_diffuse": psnr(l_1[dmask], l_c[dmask]), "psnr_oc_rest": psnr(l_1[~dmask], l_c[~dmask]),
               "psnr_ss_diffuse": psnr(l_1[dmask], l_2[dmask]), "psnr_ss_rest": psnr(l_1[~dmask], l_2[~dmask])}
        per_view.append(row)
        for k in acc:
            acc[k].append(row[k])
    result = {"room": a.room, "views": a.views, "spp": spp, "depth": depth,
              "mean": {k: float(np.mean(v)) for k, v in acc.items()}, "per_view": per_view}
    if a.json:
        with open(a.json, "w") as f:
            json.dump(result, f, indent=1)
    print(json.dumps(result["mean"], indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
