#!/usr/bin/python3
"""How much of the shading's colour an albedo follows inside objects (a diagnostic).

    /usr/bin/python3 bench/family/bake_slope.py SCENE [--maps RUN/maps] [--rung medium]

Per view and object (train/IndexMA; emitter pixels left out), the slope of the albedo's log
chromaticity (ln R/G, ln B/G) on the true shading's (train/ImageHDR / train/BaseCol), both
centred per object, pooled over objects, for the prior candidates' mean (1_single_view_prediction/
RUNG, sRGB PNG decoded with gamma 2.2), the true albedo, and a run's albedo maps (--maps: the
maps folder of `iif run`, <view>/albedo.exr). The true albedo's own slope is not 0 (the shading
estimate HDR / albedo shares the albedo's texture and carries the specular part): read the other
rows against it. docs/inverse-rendering.md, "The baked colour by regression".
"""
import argparse
import glob
import os

import numpy as np
import OpenImageIO as oiio


def read(path):
    return oiio.ImageBuf(path).get_pixels(oiio.FLOAT)


def log_chroma(v):
    v = np.maximum(v[..., :3], 1e-4)
    return np.stack([np.log(v[..., 0] / v[..., 1]), np.log(v[..., 2] / v[..., 1])], -1)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene")
    ap.add_argument("--maps", default="")
    ap.add_argument("--rung", default="medium")
    ap.add_argument("--min-pixels", type=int, default=30)
    a = ap.parse_args()
    S = a.scene
    sums = {}  # albedo source -> object -> [Sxx, Sxy, pixels]
    for path in sorted(glob.glob(f"{S}/train/BaseCol/*.exr")):
        v = os.path.basename(path)[:-4]
        albedo = read(path)
        shading = read(f"{S}/train/ImageHDR/{v}.exr")[..., :3] / np.maximum(albedo[..., :3], 0.02)
        ids = read(f"{S}/train/IndexMA/{v}.exr")[..., 0].astype(int)
        emit_path = f"{S}/train/Emit/{v}.exr"
        emitter = read(emit_path)[..., :3].sum(-1) > 0 if os.path.exists(emit_path) else np.zeros(ids.shape, bool)
        x = log_chroma(shading)
        sources = {"truth": albedo}
        cands = sorted(glob.glob(f"{S}/1_single_view_prediction/{a.rung}/albedo/{v}_*.png"))
        if cands:
            sources["candidates"] = np.mean([read(c) for c in cands], 0) ** 2.2
        if a.maps:
            sources["run"] = read(f"{a.maps}/{v}/albedo.exr")
        for name, img in sources.items():
            y = log_chroma(img)
            per = sums.setdefault(name, {})
            for ob in np.unique(ids):
                m = (ids == ob) & ~emitter
                if m.sum() < a.min_pixels:
                    continue
                xd, yd = x[m] - x[m].mean(0), y[m] - y[m].mean(0)
                t = per.setdefault(int(ob), [0.0, 0.0, 0])
                t[0] += float((xd * xd).sum())
                t[1] += float((xd * yd).sum())
                t[2] += int(m.sum())
    for name, per in sums.items():
        Sxx = sum(t[0] for t in per.values())
        Sxy = sum(t[1] for t in per.values())
        n = sum(t[2] for t in per.values())
        print(f"{name:10s} pooled slope {Sxy / Sxx:+.3f}   (rms within-object ln chroma of the shading {np.sqrt(Sxx / 2 / n):.3f})")
        print("           per object: " + " ".join(f"{ob}:{t[1] / t[0]:+.2f}" for ob, t in sorted(per.items()) if t[0] > 0))


if __name__ == "__main__":
    main()
