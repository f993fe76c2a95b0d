"""Raw Cycles passes (make_room.py) -> the IIF / FIPT scene layout that scene.load_fipt reads.

    /usr/bin/python3 bench/cycles/to_iif.py --room DIR        (DIR holds room.json, raw/, scene.obj, train/transforms.json)

Writes, as nodes/synth/dataset.cpp does for our generator (docs/file-formats.md):
  train/ImageHDR/{i:03d}_0001.exr      Cycles' Combined pass (linear radiance, float)
  train/Image/{i:03d}_0001.png         8-bit LDR = round(255 * crf_c(clip(exposure_i * HDR, 0, 1)))
  train/Image/cam/exposure.npy         float32 [N]: 0.8 / (90th percentile of the view's non-emitter
                                       luminance), times a seeded per-view jitter in [1/1.15, 1.15]
  train/Image/cam/crf.npy              float32 [3, 1024] on x = i / 1023: a per-channel response of
                                       another family than our generator's (an exponential shoulder,
                                       f_c(x) = (1 - exp(-k_c x^p_c)) / (1 - exp(-k_c)), room-specific k, p)
  train/{BaseCol,Roughness,Metallic,Emit}/{i:03d}_0001.exr   the AOV / Emit passes (grey maps in 3 channels)
  train/IndexMA/{i:03d}_0001.exr       mesh object index at the pixel centre (IndexOB - 1), -1 = nothing
  train/IndexMA/object_ids.txt         per view the sorted object ids it contains
  cycles_report.json                   per-object coverage, per-emitter visibility and viewing angles,
                                       render seconds, the checks below
Checks (a failure exits 1 naming the view): every map finite; albedo, roughness, metallic in [0, 1];
ids integral and within the OBJ's objects; pixels with emission belong to the spec's emitters.
"""
import argparse
import json
import math
import os
import sys

import numpy as np
import OpenImageIO as oiio

LUMA = np.array([0.2126, 0.7152, 0.0722])
FACE_NORMALS = {"+x": (1, 0, 0), "-x": (-1, 0, 0), "+y": (0, 1, 0), "-y": (0, -1, 0), "+z": (0, 0, 1), "-z": (0, 0, -1)}


class CheckError(Exception):
    pass


def read_layers(path):
    inp = oiio.ImageInput.open(path)
    if inp is None:
        raise CheckError("%s: %s" % (path, oiio.geterror()))
    names = inp.spec().channelnames
    px = inp.read_image(format="float")
    inp.close()
    layers = {}
    for c, n in enumerate(names):
        parts = n.split(".")
        layers.setdefault(parts[-2], {})[parts[-1]] = px[..., c]
    def get(layer, chans):
        if layer not in layers:
            raise CheckError("%s: no %s pass (layers: %s)" % (path, layer, ", ".join(sorted(layers))))
        return np.stack([layers[layer][c] for c in chans], axis=-1).astype(np.float32)
    return get


def write_exr(path, img):
    img = np.ascontiguousarray(img, dtype=np.float32)
    if img.ndim == 2:
        img = img[..., None]
    spec = oiio.ImageSpec(img.shape[1], img.shape[0], img.shape[2], oiio.FLOAT)
    out = oiio.ImageOutput.create(path)
    if out is None or not out.open(path, spec) or not out.write_image(img):
        raise CheckError("%s: %s" % (path, oiio.geterror()))
    out.close()


def write_png(path, img_u8):
    spec = oiio.ImageSpec(img_u8.shape[1], img_u8.shape[0], img_u8.shape[2], oiio.UINT8)
    out = oiio.ImageOutput.create(path)
    if out is None or not out.open(path, spec) or not out.write_image(np.ascontiguousarray(img_u8)):
        raise CheckError("%s: %s" % (path, oiio.geterror()))
    out.close()


def crf_table(k, p, n=1024):
    x = np.arange(n, dtype=np.float64) / (n - 1)
    return np.stack([(1 - np.exp(-kc * x ** pc)) / (1 - np.exp(-kc)) for kc, pc in zip(k, p)]).astype(np.float32)


def apply_crf(table, x):
    grid = np.arange(table.shape[1], dtype=np.float64) / (table.shape[1] - 1)
    return np.stack([np.interp(np.clip(x[..., c], 0, 1), grid, table[c]) for c in range(3)], axis=-1)


def view_rays(frame, fov_x, W, H):
    """World-space unit ray directions of every pixel centre, from the file's FIPT camera."""
    m = np.array(frame["transform_matrix"], dtype=np.float64)
    f = 0.5 * W / math.tan(0.5 * fov_x)
    u, v = np.meshgrid(np.arange(W) + 0.5, np.arange(H) + 0.5)
    d_cam = np.stack([-(u - W / 2) / f, -(v - H / 2) / f, np.ones_like(u)], axis=-1)
    d = d_cam @ m[:3, :3].T
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def write_truth_emitters(room_dir, names):
    """truth/emitters.json: every true emitting triangle (global OBJ order) and its radiance, the
    format eval.emitters_file reads (docs/file-formats.md), so eval.emitters can score the solve's
    power per object, seen or unseen, on a room our generator did not make."""
    with open(os.path.join(room_dir, "raw", "materials.json")) as fh:
        mats = json.load(fh)
    entries = []
    for e in mats["emitters"]:
        obj = names.index(e["object"])
        entries += [{"triangle": int(t), "object": obj, "radiance": [float(x) for x in e["radiance"]]}
                    for t in e["triangles"]]
    os.makedirs(os.path.join(room_dir, "truth"), exist_ok=True)
    with open(os.path.join(room_dir, "truth", "emitters.json"), "w") as fh:
        json.dump({"format": "iif.emitters", "version": 1, "emitters": entries}, fh, indent=1)


def convert(room_dir):
    with open(os.path.join(room_dir, "room.json")) as fh:
        spec = json.load(fh)
    with open(os.path.join(room_dir, "raw", "render.json")) as fh:
        meta = json.load(fh)
    with open(os.path.join(room_dir, "train", "transforms.json")) as fh:
        transforms = json.load(fh)
    names = meta["object_names"]
    n_obj = len(names)
    emitter_ids = {e["object"]: e for e in meta["emitters"]}
    r = spec["render"]
    W, H, N = r["width"], r["height"], len(spec["cameras"])
    table = crf_table(spec["crf"]["k"], spec["crf"]["p"])
    rng = np.random.default_rng(abs(hash_text(spec["name"])) % (2 ** 32))
    for d in ("Image/cam", "ImageHDR", "BaseCol", "Roughness", "Metallic", "Emit", "IndexMA"):
        os.makedirs(os.path.join(room_dir, "train", d), exist_ok=True)
    exposures, id_lines = [], []
    views_per_object = [0] * n_obj
    pixels_per_object = [0] * n_obj
    emit_views = {i: 0 for i in emitter_ids}
    emit_pixels = {i: 0 for i in emitter_ids}
    angles = {i: [] for i in emitter_ids}
    saturated = [0, 0]
    on_emitter = [0, 0]  # emitting pixels, of which the centre id is an emitter
    albedo_range = [1e9, -1e9]
    for v in range(N):
        name = "%03d_0001" % v
        get = read_layers(os.path.join(room_dir, "raw", name + "_beauty.exr"))
        hdr, albedo = get("Combined", "RGB"), get("BaseCol", "RGB")
        rough, metal, emission = get("Roughness", "X")[..., 0], get("Metallic", "X")[..., 0], get("Emit", "RGB")
        idx = read_layers(os.path.join(room_dir, "raw", name + "_id.exr"))("IndexOB", "X")[..., 0]
        where = "view %s" % name
        for label, a in (("Combined", hdr), ("BaseCol", albedo), ("Roughness", rough), ("Metallic", metal),
                         ("Emit", emission), ("IndexOB", idx)):
            if not np.all(np.isfinite(a)):
                raise CheckError("%s: %s has non-finite values" % (where, label))
        for label, a in (("BaseCol", albedo), ("Roughness", rough), ("Metallic", metal)):
            if a.min() < -1e-4 or a.max() > 1 + 1e-4:
                raise CheckError("%s: %s outside [0, 1]: [%g, %g]" % (where, label, a.min(), a.max()))
        albedo_range = [min(albedo_range[0], float(albedo.min())), max(albedo_range[1], float(albedo.max()))]
        if np.abs(idx - np.round(idx)).max() > 1e-3:
            raise CheckError("%s: IndexOB is not integral" % where)
        ids = np.round(idx).astype(np.int64) - 1
        if ids.max() >= n_obj or ids.min() < -1:
            raise CheckError("%s: object id %d outside the %d objects" % (where, ids.max(), n_obj))
        emitting = emission.max(axis=-1) > 0
        # an emitting pixel's centre may fall just off the emitter (the pass is a footprint average):
        # a pixel whose centre is a non-emitter and whose emission is large would be a wrong id
        max_le = max((max(e["radiance"]) for e in emitter_ids.values()), default=0.0)
        # (0.9: the footprint coverage of an edge pixel is a Monte-Carlo estimate and may pass 1/2)
        stray = emitting & ~np.isin(ids, list(emitter_ids)) & (emission.max(axis=-1) > 0.9 * max_le)
        if np.any(stray):
            raise CheckError("%s: %d pixels emit at full strength on non-emitter objects" % (where, int(stray.sum())))
        on_emitter[0] += int(emitting.sum())
        on_emitter[1] += int((emitting & np.isin(ids, list(emitter_ids))).sum())
        rays = None
        for e, info in emitter_ids.items():
            mask = (ids == e) & emitting
            if mask.any():
                emit_views[e] += 1
                emit_pixels[e] += int(mask.sum())
                normal = [FACE_NORMALS[f] for f in info["faces"] if f in FACE_NORMALS]
                if len(normal) == 1:
                    rays = view_rays(transforms["frames"][v], transforms["camera_angle_x"], W, H) if rays is None else rays
                    cosv = np.abs(rays[mask] @ np.array(normal[0], dtype=np.float64))
                    angles[e] += list(np.degrees(np.arcsin(np.clip(cosv, 0, 1))))
        # exposure and LDR as our generator does (dataset.cpp), through this room's response
        lum = hdr[~emitting] @ LUMA
        p90 = float(np.sort(lum)[min(len(lum) - 1, int(0.9 * len(lum)))]) if len(lum) else 0.0
        exposure = (0.8 / p90 if p90 > 1e-6 else 1.0) * math.exp(math.log(1.15) * (2 * rng.uniform() - 1))
        exposures.append(exposure)
        ldr = np.floor(apply_crf(table, exposure * hdr.astype(np.float64)) * 255 + 0.5).astype(np.uint8)
        if emitting.any():
            saturated[0] += int(emitting.sum())
            saturated[1] += int((ldr[emitting].max(axis=-1) >= 252).sum())
        counts = np.bincount(ids[ids >= 0].ravel(), minlength=n_obj)
        for o in range(n_obj):
            pixels_per_object[o] += int(counts[o])
            views_per_object[o] += int(counts[o] >= 0.002 * W * H)
        id_lines.append(" ".join(str(o) for o in range(n_obj) if counts[o] > 0))
        t = os.path.join(room_dir, "train")
        write_png(os.path.join(t, "Image", name + ".png"), ldr)
        write_exr(os.path.join(t, "ImageHDR", name + ".exr"), hdr)
        write_exr(os.path.join(t, "BaseCol", name + ".exr"), np.clip(albedo, 0, 1))
        write_exr(os.path.join(t, "Roughness", name + ".exr"), np.repeat(np.clip(rough, 0, 1)[..., None], 3, -1))
        write_exr(os.path.join(t, "Metallic", name + ".exr"), np.repeat(np.clip(metal, 0, 1)[..., None], 3, -1))
        write_exr(os.path.join(t, "Emit", name + ".exr"), emission)
        write_exr(os.path.join(t, "IndexMA", name + ".exr"), np.repeat(ids[..., None].astype(np.float32), 3, -1))
        reference = os.path.join(room_dir, "raw", name + "_reference.exr")
        if os.path.exists(reference):
            os.makedirs(os.path.join(room_dir, "truth", "reference"), exist_ok=True)
            write_exr(os.path.join(room_dir, "truth", "reference", name + ".exr"), read_layers(reference)("Combined", "RGB"))
    write_truth_emitters(room_dir, names)
    np.save(os.path.join(room_dir, "train", "Image", "cam", "exposure.npy"), np.array(exposures, dtype=np.float32))
    np.save(os.path.join(room_dir, "train", "Image", "cam", "crf.npy"), table)
    with open(os.path.join(room_dir, "train", "IndexMA", "object_ids.txt"), "w") as fh:
        fh.write("\n".join(id_lines) + "\n")

    def angle_stats(a):
        return None if not a else {"min": float(np.min(a)), "median": float(np.median(a)), "max": float(np.max(a))}

    report = {
        "room": spec["name"], "split": spec["split"], "views": N, "width": W, "height": H, "spp": r["spp"],
        "max_bounces": r["max_bounces"], "objects": n_obj, "triangles": meta["triangles"],
        "object_names": names, "blender": meta["blender"], "threads": meta["threads"],
        "render_seconds_total": float(sum(meta["render_seconds"])),
        "render_seconds_per_view": float(np.mean(meta["render_seconds"])),
        "views_per_object": dict(zip(names, views_per_object)),
        "objects_seen_by_fewer_than_2_views": [n for n, c in zip(names, views_per_object) if c < 2],
        "emitters": [{"name": names[e], "object": e, "radiance": info["radiance"], "faces": info["faces"],
                      "views_seen": emit_views[e], "emitting_pixels": emit_pixels[e],
                      "view_angle_to_surface_deg": angle_stats(angles[e])} for e, info in emitter_ids.items()],
        "emitting_pixels_on_emitter_ids": on_emitter[1] / on_emitter[0] if on_emitter[0] else None,
        "emitter_saturated_fraction": saturated[1] / saturated[0] if saturated[0] else None,
        "albedo_range": albedo_range,
        "exposure": {"min": float(np.min(exposures)), "max": float(np.max(exposures))},
        "crf": spec["crf"],
    }
    with open(os.path.join(room_dir, "cycles_report.json"), "w") as fh:
        json.dump(report, fh, indent=1)
    return report


def hash_text(s):
    h = 1469598103934665603
    for ch in s.encode():
        h = ((h ^ ch) * 1099511628211) % (2 ** 64)
    return h


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--room", required=True)
    a = ap.parse_args()
    try:
        rep = convert(a.room)
    except CheckError as e:
        print("to_iif: %s: %s" % (a.room, e), file=sys.stderr)
        return 1
    print(json.dumps({k: rep[k] for k in ("room", "views", "objects", "render_seconds_total")}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
