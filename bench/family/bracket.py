#!/usr/bin/env python3
"""A bracketed LDR variant of a scene that records its HDR images and camera response.

    /usr/bin/python3 bench/family/bracket.py SCENE OUT [--every 4] [--first 1] [--stops 6] [--add]

Every `every`-th view from `first` is re-exposed `stops` EV darker: its PNG becomes
round(255 * crf(clip(exposure * 2^-stops * HDR, 0, 1))) from train/ImageHDR/<view>.exr through
the scene's own response (train/Image/cam/crf.npy), and train/Image/cam/exposure.npy says so;
the scene's LDR PNGs are that formula at the recorded exposure (to the byte on the Cycles rooms,
within one step on the generator's scenes). A shorter exposure among the frames is what a capture with
auto-exposure or exposure brackets has, and it reads the lights below the clip, which the normal
frames cannot (docs/results.md, "The refinement where the lighting is measured"). Everything else
is hard-linked from SCENE (candidates, truth, mesh), so OUT costs only the re-exposed PNGs.
The defaults keep views 0, 8, 16 (the re-render evaluation's) and 4, 12, 20 (the fit's held-out
views) at their exposure: views 1, 5, 9, ... are the dark ones.

With --add the dark frames are *added* as new views after the last one, at the poses of the
chosen views, which keep their normal exposure. With --every 1 --first 0 (protocol.py's
`ldr-aeb`) every pose has both, as a capture with exposure bracketing has. A new view takes every
per-view file of its pose (ground truth, object ids, and the candidates, as a user would run
the single-view priors on the normal frame of each pose) under its own name, a frame in
transforms.json and a line in IndexMA/object_ids.txt.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import OpenImageIO as oiio

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "cycles"))
import to_iif  # noqa: E402  (the rooms' response and PNG writer: bench/cycles/to_iif.py)


def read(path, fmt=oiio.FLOAT):
    inp = oiio.ImageInput.open(path)
    if inp is None:
        raise SystemExit("bracket.py: cannot read %s: %s" % (path, oiio.geterror()))
    x = np.asarray(inp.read_image(format=fmt))
    inp.close()
    return x


def ldr(hdr, exposure, crf):
    """The LDR bytes as bench/cycles/to_iif.py writes them: round(255 crf(clip(exposure HDR, 0, 1)))."""
    return np.floor(to_iif.apply_crf(crf, exposure * hdr[..., :3].astype(np.float64)) * 255 + 0.5).astype(np.uint8)


def bracket(scene, out, every=4, first=1, stops=6, add=False):
    train = os.path.join(scene, "train")
    cam = os.path.join(train, "Image", "cam")
    for f in (os.path.join(cam, "crf.npy"), os.path.join(cam, "exposure.npy"), os.path.join(train, "ImageHDR")):
        if not os.path.exists(f):
            raise SystemExit("bracket.py: %s has no %s (a bracketed variant needs the HDR images and the response)"
                             % (scene, os.path.relpath(f, scene)))
    if os.path.exists(out):
        shutil.rmtree(out)
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    subprocess.run(["cp", "-al", scene, out], check=True)  # hard links: nothing of SCENE is written below
    crf = np.load(os.path.join(cam, "crf.npy"))
    exposure = np.load(os.path.join(cam, "exposure.npy")).astype(np.float32)
    views = sorted(f[:-4] for f in os.listdir(os.path.join(train, "ImageHDR")) if f.endswith(".exr"))
    if len(views) != len(exposure):
        raise SystemExit("bracket.py: %d HDR views but %d exposures in %s" % (len(views), len(exposure), cam))
    dark = list(range(first, len(views), every))
    if add:
        exposure = np.concatenate([exposure, exposure[dark]])
        add_views(out, {views[v]: "%03d_0001" % (len(views) + i) for i, v in enumerate(dark)})
    for i, v in enumerate(dark):
        target = len(views) + i if add else v
        exposure[target] *= 2.0 ** -stops
        png = os.path.join(out, "train", "Image", "%03d_0001.png" % target)
        if os.path.exists(png):
            os.unlink(png)  # the hard link, not SCENE's file
        to_iif.write_png(png, ldr(read(os.path.join(train, "ImageHDR", views[v] + ".exr")), exposure[target], crf))
    npy = os.path.join(out, "train", "Image", "cam", "exposure.npy")
    os.unlink(npy)
    np.save(npy, exposure)
    return dark


def add_views(out, names):
    """A new view per `names` entry (source view -> new view name) at its source's pose: a frame in
    transforms.json and a line in IndexMA/object_ids.txt (both in the sources' order after the
    last view), and hard links to every per-view file of the source but its image."""
    train = os.path.join(out, "train")
    tf_path = os.path.join(train, "transforms.json")
    with open(tf_path) as f:
        tf = json.load(f)
    frames = {os.path.basename(fr["file_path"]): fr for fr in tf["frames"]}
    for source, name in names.items():
        frame = frames[source]
        tf["frames"].append(dict(frame, file_path=os.path.join(os.path.dirname(frame["file_path"]), name)))
    os.unlink(tf_path)  # the hard link
    with open(tf_path, "w") as f:
        json.dump(tf, f, indent=1)
    ids = os.path.join(train, "IndexMA", "object_ids.txt")
    if os.path.exists(ids):
        with open(ids) as f:
            lines = f.read().splitlines()
        os.unlink(ids)
        with open(ids, "w") as f:
            f.write("\n".join(lines + [lines[int(source[:3])] for source in names]) + "\n")
    image_dir = os.path.join(train, "Image")
    for root, _, files in os.walk(out):
        if root == image_dir:
            continue
        for fname in files:
            end = fname.find("_0001") + len("_0001")  # the view name: NNN_0001
            source = fname[:end] if end >= len("_0001") else None
            if source in names:
                os.link(os.path.join(root, fname), os.path.join(root, names[source] + fname[end:]))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene")
    ap.add_argument("out")
    ap.add_argument("--every", type=int, default=4)
    ap.add_argument("--first", type=int, default=1)
    ap.add_argument("--stops", type=float, default=6.0)
    ap.add_argument("--add", action="store_true", help="add the dark frames as new views at those poses")
    a = ap.parse_args()
    dark = bracket(a.scene, a.out, a.every, a.first, a.stops, a.add)
    print("%s: views %s %s %g EV darker" % (a.out, dark, "bracketed by new views" if a.add else "re-exposed", a.stops))
    return 0


if __name__ == "__main__":
    sys.exit(main())
