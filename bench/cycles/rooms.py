"""The Cycles benchmark family: room definitions and camera placement (pure Python).

A room is a dict: size (W, D, H) in metres (x in [0, W], y in [0, D], z up from the floor), the
shell's six materials, the objects (shape + material; `emit` = the faces that carry the emitting
material and their radiance), the camera regions (floor rectangles) and the render settings.
`resolve(name, overrides)` turns it into the JSON spec that make_room.py renders: the cameras
become explicit poses (seeded by the room's name), so the spec alone determines the output and
its hash keys the cache.

Materials (Principled BSDF): base / roughness are a constant or a procedural texture of the
world position, {"tex": "checker" | "noise" | "wave" | "rings" | "brick", "scale": s, "a": .., "b": ..,
"axes": "xy" | "yz" | "xz" ...}: a and b are the two colours (or values) the texture's factor mixes.
metallic is 0 or 1; specular 0.5 (F0 = 0.04) unless given.

Roles the family is built to cover (docs/benchmark-family.md): `studio` is the *tune* room;
`gallery` has an emitter seen only at grazing angles (the wall strip), `office` one that no view
sees (the uplight on the wardrobe, above every camera), `loft` coloured lights and a partition.
"""
import copy
import math
import random

import geometry


def mat(base, roughness, metallic=0.0, specular=0.5):
    return {"base": base, "roughness": roughness, "metallic": metallic, "specular": specular}


def tex(kind, scale, a, b, **kw):
    d = {"tex": kind, "scale": scale, "a": a, "b": b}
    d.update(kw)
    return d


GOLD = mat([1.0, 0.77, 0.34], 0.2, 1.0)
COPPER = mat([0.95, 0.64, 0.54], 0.3, 1.0)
CHROME = mat([0.9, 0.9, 0.9], 0.06, 1.0)
STEEL = mat([0.56, 0.57, 0.58], 0.35, 1.0)
ALUMINIUM = mat([0.91, 0.92, 0.92], 0.4, 1.0)
BLACK_METAL = mat([0.25, 0.25, 0.26], 0.45, 1.0)


def box(name, lo, hi, material, skip=("-z",), emit=None, **kw):
    o = {"name": name, "shape": "box", "lo": list(lo), "hi": list(hi), "skip": list(skip), "material": material}
    if emit:
        o["emit"] = emit
    o.update(kw)
    return o


def cyl(name, base, radius, height, material, caps=("top",), emit=None, **kw):
    o = {"name": name, "shape": "cylinder", "base": list(base), "radius": radius, "height": height,
         "caps": list(caps), "material": material}
    if emit:
        o["emit"] = emit
    o.update(kw)
    return o


def ball(name, center, radius, material, emit=None, **kw):
    o = {"name": name, "shape": "sphere", "center": list(center), "radius": radius, "material": material}
    if emit:
        o["emit"] = emit
    o.update(kw)
    return o


def emit(faces, radiance):
    return {"faces": list(faces), "radiance": list(radiance)}


# flat_materials = 1 replaces every texture by the mean of its two colours / values: the variant
# our own path tracer can render from raw/materials.json (bench/render/cycles_room_render.cpp).
# reference_*: every reference_stride-th view rendered a second time (independent seed) at
# reference_spp, the re-render evaluation's views and sample count (graphs/iif.json render_eval:
# view_stride 8, spp 512), for the ceiling of rgb_ldr_psnr (graphs/rerender_ceiling.json).
RENDER_FULL = {"width": 160, "height": 120, "fov_x_deg": 65.0, "spp": 256, "max_bounces": 12, "views": 24,
               "flat_materials": 0, "reference_stride": 8, "reference_spp": 512}


def tiny():
    return {
        "size": [3.0, 2.6, 2.4],
        "render": {"width": 64, "height": 48, "fov_x_deg": 70.0, "spp": 16, "max_bounces": 4, "views": 6,
                   "flat_materials": 0, "reference_stride": 8, "reference_spp": 16},
        "shell": {
            "floor": mat(tex("checker", 4.0, [0.75, 0.7, 0.6], [0.2, 0.22, 0.25]), 0.6),
            "ceiling": mat([0.8, 0.8, 0.78], 0.9),
            "wall_south": mat(tex("noise", 3.0, [0.7, 0.6, 0.45], [0.5, 0.42, 0.3]), 0.8),
            "wall_north": mat([0.35, 0.45, 0.55], 0.7),
            "wall_west": mat([0.6, 0.62, 0.55], 0.85),
            "wall_east": mat([0.55, 0.35, 0.3], 0.8),
        },
        "objects": [
            box("ceiling_light", (1.1, 0.9, 2.36), (1.9, 1.7, 2.4), mat([0.9, 0.9, 0.9], 0.5), skip=("+z",),
                emit=emit(["-z"], [9.0, 8.5, 7.5])),
            ball("gold_ball", (0.9, 1.7, 0.3), 0.3, GOLD),
            box("red_cube", (1.8, 0.6, 0.0), (2.4, 1.2, 0.5), mat([0.6, 0.08, 0.06], 0.15)),
        ],
        "camera_regions": [[0.4, 0.3, 2.6, 2.3]],
        "pitch_deg": [-40.0, 5.0],
        "crf": {"k": [1.0, 0.8, 0.6], "p": [0.48, 0.5, 0.52]},
    }


def studio():
    fabric = tex("noise", 12.0, [0.45, 0.15, 0.12], [0.33, 0.1, 0.09], detail=6.0)
    light_wood = tex("wave", 3.0, [0.62, 0.45, 0.28], [0.48, 0.32, 0.18], distortion=6.0)
    return {
        "size": [5.0, 4.2, 2.7],
        "render": dict(RENDER_FULL),
        "shell": {
            "floor": mat(tex("wave", 2.5, [0.55, 0.38, 0.22], [0.38, 0.24, 0.13], distortion=4.0), 0.45),
            "ceiling": mat(tex("noise", 4.0, [0.86, 0.86, 0.84], [0.78, 0.78, 0.76]), 0.9),
            "wall_south": mat([0.35, 0.42, 0.5], 0.8),
            "wall_north": mat(tex("checker", 6.0, [0.8, 0.76, 0.62], [0.55, 0.62, 0.5], axes="xz"), 0.7),
            "wall_west": mat(tex("noise", 5.0, [0.7, 0.55, 0.4], [0.58, 0.44, 0.31]), 0.85),
            "wall_east": mat([0.75, 0.74, 0.7], 0.9),
        },
        "objects": [
            box("ceiling_panel", (2.0, 1.6, 2.66), (3.0, 2.6, 2.7), mat([0.9, 0.9, 0.9], 0.5), skip=("+z",),
                emit=emit(["-z"], [10.0, 9.5, 8.5])),
            cyl("lamp_pole", (0.45, 3.7, 0.0), 0.02, 1.5, STEEL),
            cyl("lamp_shade", (0.45, 3.7, 1.5), 0.18, 0.25, mat([0.9, 0.8, 0.6], 0.8),
                emit=emit(["side"], [6.0, 3.5, 1.5])),
            box("sofa_seat", (0.3, 0.4, 0.0), (2.2, 1.3, 0.45), mat(fabric, 0.95), skip=("-z", "-y")),
            box("sofa_back", (0.3, 0.15, 0.0), (2.2, 0.4, 0.9), mat(fabric, 0.95)),
            box("table_top", (1.4, 1.8, 0.42), (2.6, 2.5, 0.47),
                mat(tex("rings", 6.0, [0.35, 0.2, 0.1], [0.22, 0.12, 0.06], distortion=3.0), 0.2), skip=()),
            box("table_leg_0", (1.45, 1.85, 0.01), (1.5, 1.9, 0.42), CHROME, skip=("-z", "+z")),
            box("table_leg_1", (2.5, 1.85, 0.01), (2.55, 1.9, 0.42), CHROME, skip=("-z", "+z")),
            box("table_leg_2", (1.45, 2.4, 0.01), (1.5, 2.45, 0.42), CHROME, skip=("-z", "+z")),
            box("table_leg_3", (2.5, 2.4, 0.01), (2.55, 2.45, 0.42), CHROME, skip=("-z", "+z")),
            ball("gold_sphere", (2.2, 2.15, 0.56), 0.09, GOLD),
            cyl("glossy_vase", (1.7, 2.1, 0.47), 0.07, 0.3, mat([0.85, 0.85, 0.8], 0.05)),
            box("bookshelf", (3.6, 3.85, 0.0), (4.9, 4.2, 1.9), mat(light_wood, 0.55), skip=("-z", "+y")),
            box("books", (3.7, 3.78, 1.0), (4.8, 3.85, 1.3),
                mat(tex("wave", 14.0, [0.6, 0.12, 0.1], [0.1, 0.2, 0.45], distortion=0.5), 0.6), skip=("+y",)),
            box("rug", (1.2, 1.4, 0.0), (3.0, 2.9, 0.01),
                mat(tex("checker", 8.0, [0.7, 0.6, 0.4], [0.3, 0.25, 0.2]), 0.95)),
            box("cabinet", (4.4, 0.2, 0.0), (4.95, 1.6, 0.8), mat([0.82, 0.8, 0.75], 0.3), skip=("-z", "+z")),
            box("cabinet_top", (4.38, 0.18, 0.8), (4.97, 1.62, 0.83), mat([0.04, 0.04, 0.045], 0.08), skip=()),
            cyl("copper_kettle", (4.65, 0.9, 0.83), 0.1, 0.18, COPPER),
            box("picture", (2.0, 4.18, 1.3), (3.2, 4.2, 2.0),
                mat(tex("noise", 3.0, [0.85, 0.5, 0.2], [0.15, 0.35, 0.7], detail=3.0), 0.4), skip=("+y",)),
        ],
        "camera_regions": [[0.4, 1.4, 4.3, 3.6]],
        "pitch_deg": [-35.0, 8.0],
        "crf": {"k": [0.7, 0.9, 1.2], "p": [0.5, 0.47, 0.45]},
    }


def gallery():
    return {
        "size": [8.0, 3.6, 3.0],
        "render": dict(RENDER_FULL),
        "shell": {
            "floor": mat(tex("checker", 2.5, [0.8, 0.8, 0.78], [0.25, 0.25, 0.27]), tex("checker", 2.5, 0.1, 0.35)),
            "ceiling": mat([0.8, 0.8, 0.8], 0.9),
            "wall_south": mat(tex("noise", 2.0, [0.85, 0.83, 0.8], [0.6, 0.58, 0.55], detail=8.0), 0.5),
            "wall_north": mat([0.45, 0.08, 0.07], 0.7),
            "wall_west": mat([0.5, 0.5, 0.52], 0.8),
            "wall_east": mat([0.5, 0.5, 0.52], 0.8),
        },
        "objects": [
            # Flush on the south wall at the far end: the cameras stand near that wall at x <= 3.5,
            # so they see it only along the wall (grazing).
            box("wall_strip", (6.6, 0.0, 1.9), (7.8, 0.03, 2.3), mat([0.9, 0.9, 0.9], 0.5), skip=("-y",),
                emit=emit(["+y"], [3.0, 5.0, 9.0]), target=False, expect="grazing"),
            box("ceiling_light_0", (3.5, 1.4, 2.96), (4.5, 2.2, 3.0), mat([0.9, 0.9, 0.9], 0.5), skip=("+z",),
                emit=emit(["-z"], [9.0, 8.0, 6.5])),
            box("ceiling_light_1", (5.5, 1.4, 2.96), (6.5, 2.2, 3.0), mat([0.9, 0.9, 0.9], 0.5), skip=("+z",),
                emit=emit(["-z"], [8.0, 8.0, 8.0])),
            box("pedestal_0", (2.0, 2.6, 0.0), (2.5, 3.1, 1.0), mat([0.85, 0.85, 0.85], 0.1)),
            box("pedestal_1", (4.0, 2.6, 0.0), (4.5, 3.1, 1.0), mat([0.85, 0.85, 0.85], 0.1)),
            box("pedestal_2", (6.0, 2.6, 0.0), (6.5, 3.1, 1.0), mat([0.03, 0.03, 0.03], 0.05)),
            ball("chrome_sphere", (2.25, 2.85, 1.2), 0.2, CHROME),
            cyl("copper_column", (4.25, 2.85, 1.0), 0.12, 0.5, COPPER),
            ball("gold_sphere", (6.25, 2.85, 1.18), 0.18, GOLD),
            box("bench", (4.6, 1.5, 0.35), (6.4, 1.9, 0.45),
                mat(tex("wave", 3.0, [0.5, 0.33, 0.18], [0.35, 0.22, 0.1], distortion=5.0), 0.4), skip=()),
            box("bench_leg_0", (4.7, 1.55, 0.0), (4.8, 1.85, 0.35), BLACK_METAL, skip=("-z", "+z")),
            box("bench_leg_1", (6.2, 1.55, 0.0), (6.3, 1.85, 0.35), BLACK_METAL, skip=("-z", "+z")),
            box("painting_0", (1.0, 3.58, 1.2), (2.2, 3.6, 2.0),
                mat(tex("rings", 4.0, [0.9, 0.7, 0.2], [0.2, 0.3, 0.6], distortion=2.0, axes="xz"), 0.35),
                skip=("+y",)),
            box("painting_1", (3.2, 3.58, 1.1), (4.8, 3.6, 2.1),
                mat(tex("checker", 5.0, [0.9, 0.88, 0.8], [0.1, 0.1, 0.12], axes="xz"), 0.3), skip=("+y",)),
            box("painting_2", (7.98, 1.0, 1.2), (8.0, 2.6, 2.2),
                mat(tex("noise", 2.5, [0.2, 0.6, 0.5], [0.8, 0.3, 0.3], detail=4.0), 0.45), skip=("+x",)),
        ],
        "camera_regions": [[0.5, 0.5, 3.5, 1.4]],
        "pitch_deg": [-30.0, 8.0],
        "crf": {"k": [1.4, 1.1, 0.8], "p": [0.44, 0.47, 0.5]},
    }


def office():
    return {
        "size": [6.0, 5.0, 2.8],
        "render": dict(RENDER_FULL),
        "shell": {
            "floor": mat(tex("noise", 30.0, [0.25, 0.28, 0.33], [0.14, 0.16, 0.2], detail=4.0), 1.0),
            "ceiling": mat([0.82, 0.82, 0.8], 0.9),
            "wall_south": mat(tex("wave", 8.0, [0.7, 0.7, 0.62], [0.55, 0.6, 0.5], distortion=0.0), 0.75),
            "wall_north": mat([0.62, 0.66, 0.6], 0.85),
            "wall_west": mat([0.7, 0.62, 0.5], 0.85),
            "wall_east": mat([0.6, 0.6, 0.63], 0.85),
        },
        "objects": [
            box("ceiling_panel", (1.5, 1.5, 2.76), (2.7, 2.1, 2.8), mat([0.9, 0.9, 0.9], 0.5), skip=("+z",),
                emit=emit(["-z"], [9.0, 9.0, 9.0])),
            box("wardrobe", (0.1, 3.9, 0.0), (1.6, 4.9, 2.1), STEEL, skip=("-z", "+z")),
            # On top of the wardrobe, facing the ceiling, above every camera (<= 1.8 m): no view sees it.
            box("uplight", (0.2, 4.0, 2.1), (1.5, 4.8, 2.13), mat([0.9, 0.9, 0.9], 0.5), skip=("-z",),
                emit=emit(["+z"], [12.0, 9.0, 5.0]), target=False, expect="hidden"),
            box("desk_top", (3.0, 3.6, 0.72), (5.0, 4.4, 0.76),
                mat(tex("rings", 5.0, [0.55, 0.36, 0.2], [0.4, 0.24, 0.12], distortion=4.0), 0.35), skip=()),
            box("desk_leg_0", (3.05, 3.65, 0.0), (3.1, 4.35, 0.72), mat([0.85, 0.85, 0.83], 0.4), skip=("-z", "+z")),
            box("desk_leg_1", (4.9, 3.65, 0.0), (4.95, 4.35, 0.72), mat([0.85, 0.85, 0.83], 0.4), skip=("-z", "+z")),
            box("monitor", (3.6, 4.15, 0.95), (4.6, 4.2, 1.55), mat([0.02, 0.02, 0.02], 0.05), skip=()),
            cyl("monitor_stand", (4.1, 4.25, 0.76), 0.04, 0.19, ALUMINIUM, caps=()),
            ball("desk_lamp", (3.3, 4.1, 1.05), 0.08, mat([0.9, 0.9, 0.9], 0.5), emit=emit(["all"], [2.0, 6.0, 3.0])),
            cyl("lamp_arm", (3.3, 4.1, 0.76), 0.015, 0.21, CHROME, caps=()),
            box("chair_seat", (3.7, 2.9, 0.42), (4.3, 3.4, 0.48),
                mat(tex("noise", 20.0, [0.12, 0.2, 0.45], [0.08, 0.12, 0.3]), 0.9), skip=()),
            box("chair_back", (3.7, 2.84, 0.48), (4.3, 2.9, 1.0), mat([0.1, 0.15, 0.35], 0.9), skip=()),
            cyl("chair_post", (4.0, 3.15, 0.0), 0.03, 0.42, CHROME, caps=()),
            box("filing_cabinet", (5.2, 0.2, 0.0), (5.9, 0.8, 1.1), mat([0.55, 0.06, 0.05], 0.25)),
            cyl("plant_pot", (5.5, 4.5, 0.0), 0.2, 0.45,
                mat(tex("noise", 10.0, [0.6, 0.3, 0.18], [0.45, 0.22, 0.12]), 0.8)),
            ball("plant", (5.5, 4.5, 0.75), 0.3, mat(tex("noise", 8.0, [0.1, 0.3, 0.08], [0.22, 0.45, 0.1], detail=6.0), 0.7)),
            box("whiteboard", (5.98, 1.2, 1.0), (6.0, 3.0, 2.0), mat([0.85, 0.86, 0.86], 0.1), skip=("+x",)),
        ],
        "camera_regions": [[0.5, 0.5, 5.0, 3.2]],
        "pitch_deg": [-35.0, 10.0],
        "crf": {"k": [0.6, 0.8, 1.1], "p": [0.55, 0.5, 0.47]},
    }


def loft():
    return {
        "size": [7.0, 6.0, 3.2],
        "render": dict(RENDER_FULL),
        "shell": {
            "floor": mat(tex("noise", 6.0, [0.46, 0.45, 0.43], [0.33, 0.32, 0.31], detail=8.0), 0.6),
            "ceiling": mat([0.78, 0.78, 0.78], 0.9),
            "wall_south": mat([0.82, 0.8, 0.76], 0.85),
            "wall_north": mat([0.12, 0.38, 0.4], 0.8),
            "wall_west": mat(tex("brick", 3.0, [0.55, 0.22, 0.15], [0.42, 0.17, 0.11], mortar=[0.7, 0.7, 0.68],
                                 axes="yz"), 0.9),
            "wall_east": mat([0.55, 0.55, 0.56], 0.85),
        },
        "objects": [
            box("partition", (3.4, 2.5, 0.0), (3.6, 6.0, 2.4), mat([0.8, 0.78, 0.72], 0.85), skip=("-z", "+y")),
            box("window_panel", (6.98, 1.0, 0.9), (7.0, 2.4, 2.3), mat([0.9, 0.9, 0.9], 0.5), skip=("+x",),
                emit=emit(["-x"], [5.0, 6.0, 8.0])),
            ball("red_lamp", (1.0, 5.2, 2.2), 0.12, mat([0.9, 0.9, 0.9], 0.5), emit=emit(["all"], [9.0, 1.3, 0.8])),
            ball("blue_lamp", (5.5, 5.0, 2.0), 0.12, mat([0.9, 0.9, 0.9], 0.5), emit=emit(["all"], [1.0, 2.2, 9.0])),
            box("dining_table", (4.5, 2.8, 0.74), (6.3, 4.0, 0.78), mat([0.88, 0.88, 0.86], 0.12), skip=()),
            cyl("table_base", (5.4, 3.4, 0.0), 0.08, 0.74, BLACK_METAL, caps=()),
            cyl("gold_bowl", (5.0, 3.4, 0.78), 0.15, 0.08, GOLD),
            ball("blue_ball", (5.9, 3.3, 0.88), 0.1, mat([0.05, 0.1, 0.4], 0.03)),
            box("sofa_seat", (0.4, 3.8, 0.0), (2.6, 4.7, 0.45),
                mat(tex("checker", 25.0, [0.5, 0.5, 0.5], [0.35, 0.35, 0.37]), 0.95), skip=("-z", "+y")),
            box("sofa_back", (0.4, 4.7, 0.0), (2.6, 5.0, 0.9), mat([0.3, 0.3, 0.32], 0.95)),
            box("sculpture", (2.0, 1.0, 0.0), (2.4, 1.4, 1.2), ALUMINIUM),
            cyl("ceramic_vase", (1.0, 1.0, 0.0), 0.15, 0.6, mat([0.2, 0.5, 0.3], 0.08)),
            box("rug", (0.6, 2.4, 0.0), (2.8, 3.6, 0.01),
                mat(tex("checker", 3.0, [0.75, 0.68, 0.5], [0.45, 0.15, 0.12]), 0.95)),
        ],
        "camera_regions": [[0.5, 0.5, 3.0, 3.4], [4.0, 0.5, 6.5, 2.5]],
        "pitch_deg": [-35.0, 10.0],
        "crf": {"k": [1.0, 1.3, 0.7], "p": [0.46, 0.43, 0.52]},
    }


ROOMS = {"tiny": tiny, "studio": studio, "gallery": gallery, "office": office, "loft": loft}
FAMILY = ["studio", "gallery", "office", "loft"]  # the benchmark family (tiny is CI's)
PRIOR_SEED = {"tiny": 11, "studio": 12, "gallery": 13, "office": 14, "loft": 15}  # iif scene priors --seed
SPLIT = {"studio": "tune", "gallery": "held-out", "office": "held-out", "loft": "held-out", "tiny": "ci"}


def object_table(room):
    """[(name, shape dict, material, emit or None, target flag)] in object-index order: shell first."""
    rows = [(n, None, room["shell"][n], None, True)
            for n in ("floor", "ceiling", "wall_south", "wall_north", "wall_west", "wall_east")]
    for o in room["objects"]:
        rows.append((o["name"], o, o["material"], o.get("emit"), o.get("target", True)))
    names = [r[0] for r in rows]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ValueError("object names must be unique; repeated: %s" % ", ".join(dup))
    return rows


def place_cameras(room, seed_text):
    """Hand-held poses: a position in a camera region (0.25 m clear of every furniture footprint that
    rises above the ankles), height U(1.2, 1.8) m, aimed at an object's centre (cycling over the
    objects in a seeded order) with the pitch kept in the room's range and a roll of up to 3 deg."""
    rng = random.Random(seed_text)
    W, D, H = room["size"]
    obstacles = []
    targets = []
    for name, shape, _m, _e, is_target in object_table(room):
        if shape is None:
            continue
        x0, y0, x1, y1, z1 = geometry.footprint(shape)
        if z1 > 0.05:
            obstacles.append((x0 - 0.25, y0 - 0.25, x1 + 0.25, y1 + 0.25))
        if is_target:
            targets.append(geometry.centroid(geometry.build(shape)[0]))
    rng.shuffle(targets)
    regions = room["camera_regions"]
    areas = [(r[2] - r[0]) * (r[3] - r[1]) for r in regions]
    pmin, pmax = room["pitch_deg"]
    n = room["render"]["views"]
    cams = []
    for v in range(n):
        t = targets[v % len(targets)]
        best = None
        for _ in range(400):
            r = rng.choices(regions, weights=areas)[0]
            p = (rng.uniform(r[0], r[2]), rng.uniform(r[1], r[3]), rng.uniform(1.2, 1.8))
            if any(o[0] < p[0] < o[2] and o[1] < p[1] < o[3] for o in obstacles):
                continue
            d = [t[i] + rng.uniform(-0.15, 0.15) - p[i] for i in range(3)]
            horiz = math.hypot(d[0], d[1])
            if horiz < 1.0:
                continue
            pitch = math.degrees(math.atan2(d[2], horiz))
            yaw = math.degrees(math.atan2(d[1], d[0]))
            cand = {"position": list(p), "yaw_deg": yaw, "pitch_deg": min(max(pitch, pmin), pmax),
                    "roll_deg": rng.uniform(-3.0, 3.0)}
            if pmin <= pitch <= pmax:
                best = cand
                break
            best = best or cand
        if best is None:
            raise RuntimeError("room: no free camera position found for view %d" % v)
        cams.append(best)
    return cams


def flatten(m):
    """The material with every texture replaced by the mean of its two colours / values."""
    def const(x):
        if isinstance(x, dict):
            a, b = x["a"], x["b"]
            return [0.5 * (p + q) for p, q in zip(a, b)] if isinstance(a, list) else 0.5 * (a + b)
        return x
    return {k: const(v) for k, v in m.items()}


def resolve(name, overrides=None):
    """The full spec of room `name` (render overrides: width, height, spp, views, max_bounces)."""
    if name not in ROOMS:
        raise KeyError("unknown room '%s' (rooms: %s)" % (name, ", ".join(ROOMS)))
    room = copy.deepcopy(ROOMS[name]())
    for k, v in (overrides or {}).items():
        if k not in room["render"]:
            raise KeyError("unknown render setting '%s' (settings: %s)" % (k, ", ".join(room["render"])))
        room["render"][k] = type(room["render"][k])(v)
    if room["render"]["flat_materials"]:
        room["shell"] = {k: flatten(m) for k, m in room["shell"].items()}
        for o in room["objects"]:
            o["material"] = flatten(o["material"])
    room["name"] = name
    room["split"] = SPLIT[name]
    object_table(room)  # checks the names
    room["cameras"] = place_cameras(room, "iif-cycles-" + name)
    return room
