"""Render one of our scenes with Blender Cycles and with iif; compare speed and pixels.

Not part of CI (needs `apt-get install blender`, and minutes). Run from the repository root:

    blender -b --factory-startup --python bench/validation/cycles_compare.py -- \
        --iif-bin build-render/bench/render_validation_scene --out /tmp/cycles_cmp \
        [--materials diffuse|glossy] [--spp 64] [--depth 5] [--width 160] [--height 120] [--threads 2]

Steps: (1) our program writes the scene (scene.json) and renders it twice with two seeds
(iif.exr, iif_seed2.exr) so that the Monte-Carlo noise of one image is known; (2) this script
builds the same scene in Cycles (one mesh, a material slot per object, emitters as Emission +
BSDF; a material without specular lobe (our `specular` = 0, metallic 0, e.g. every object of the
`diffuse` scene and the room of the `glossy` one) becomes a Diffuse BSDF with roughness 0 =
Lambert; the others a Principled BSDF with the GGX distribution, specular 0.5 = F0 0.04, no
sheen/clearcoat/tint), the same pinhole camera, box
pixel filter of width 1, no denoising, no adaptive sampling, no clamping, no glossy blur, and
max_bounces = depth - 1 (Cycles counts bounces after the first hit; our depth 1 = direct light);
(3) it renders 1 spp and spp and takes samples/s from the difference (scene sync and kernel
start-up excluded, as ours excludes the BVH build); (4) it prints (and writes comparison.json)
both renderers' samples/s, the image means, the RMSE between Cycles and iif, the RMSE between
our two seeds (the noise level: with equal noise in both renderers, RMSE(iif, Cycles) equals it
when they converge to the same image; more means a bias), and the relative difference of 8x8
block means (median, 90th percentile). Results: docs/benchmarks.md, "Cycles comparison".
"""
import argparse
import json
import os
import subprocess
import sys
import time

import bpy
import numpy as np


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    ap = argparse.ArgumentParser()
    ap.add_argument("--iif-bin", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--materials", default="glossy", choices=["diffuse", "glossy"])
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--depth", type=int, default=5)
    ap.add_argument("--width", type=int, default=160)
    ap.add_argument("--height", type=int, default=120)
    ap.add_argument("--threads", type=int, default=2)
    return ap.parse_args(argv)


def run_iif(a, seed, image):
    cmd = [a.iif_bin, "--out", a.out, "--materials", a.materials, "--spp", str(a.spp), "--depth", str(a.depth),
           "--width", str(a.width), "--height", str(a.height), "--threads", str(a.threads), "--seed", str(seed),
           "--image", image]
    print(" ".join(cmd), flush=True)
    subprocess.run(cmd, check=True)
    with open(os.path.join(a.out, image + ".timing.json")) as f:
        return json.load(f)


def build_scene(sc, a):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    cy = scene.cycles
    cy.device = "CPU"
    cy.use_adaptive_sampling = False
    cy.use_denoising = False
    bounces = max(0, sc["max_depth"] - 1)
    cy.max_bounces = bounces
    cy.diffuse_bounces = bounces
    cy.glossy_bounces = bounces
    cy.transmission_bounces = bounces
    cy.volume_bounces = 0
    cy.transparent_max_bounces = 0
    cy.sample_clamp_direct = 0.0
    cy.sample_clamp_indirect = 0.0
    cy.blur_glossy = 0.0
    cy.caustics_reflective = True
    cy.caustics_refractive = True
    cy.pixel_filter_type = "BOX"
    cy.filter_width = 1.0
    cy.seed = 1
    r = scene.render
    cam = sc["camera"]
    W, H = cam["width"], cam["height"]
    r.resolution_x, r.resolution_y, r.resolution_percentage = W, H, 100
    r.threads_mode = "FIXED"
    r.threads = a.threads
    r.film_transparent = False
    r.image_settings.file_format = "OPEN_EXR"
    r.image_settings.color_depth = "32"
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0

    world = bpy.data.worlds.new("sky")
    world.use_nodes = True
    bg = world.node_tree.nodes["Background"]
    bg.inputs["Color"].default_value = (*sc["background"], 1.0)
    bg.inputs["Strength"].default_value = 1.0
    scene.world = world

    # Materials: one slot per object, plus one per emitter triangle (emission + that object's BSDF).
    def bsdf_material(name, m, emission=None):
        mat = bpy.data.materials.new(name)
        mat.use_nodes = True
        nt = mat.node_tree
        for n in list(nt.nodes):
            nt.nodes.remove(n)
        out = nt.nodes.new("ShaderNodeOutputMaterial")
        if sc["materials_kind"] == "diffuse" or (m["specular"] == 0 and m["metallic"] == 0):
            b = nt.nodes.new("ShaderNodeBsdfDiffuse")
            b.inputs["Color"].default_value = (*m["albedo"], 1.0)
            b.inputs["Roughness"].default_value = 0.0  # Lambert
        else:
            b = nt.nodes.new("ShaderNodeBsdfPrincipled")
            b.distribution = "GGX"
            b.inputs["Base Color"].default_value = (*m["albedo"], 1.0)
            b.inputs["Metallic"].default_value = m["metallic"]
            b.inputs["Roughness"].default_value = m["roughness"]
            b.inputs["Specular"].default_value = 0.5 * m["specular"]  # F0 = 0.08 * specular = 0.04
            b.inputs["Specular Tint"].default_value = 0.0
            b.inputs["Sheen"].default_value = 0.0
            b.inputs["Clearcoat"].default_value = 0.0
        shader = b.outputs[0]
        if emission is not None:
            e = nt.nodes.new("ShaderNodeEmission")
            e.inputs["Color"].default_value = (*emission, 1.0)
            e.inputs["Strength"].default_value = 1.0  # radiance = colour x strength
            add = nt.nodes.new("ShaderNodeAddShader")
            nt.links.new(e.outputs[0], add.inputs[0])
            nt.links.new(shader, add.inputs[1])
            shader = add.outputs[0]
        nt.links.new(shader, out.inputs["Surface"])
        return mat

    mesh = bpy.data.meshes.new("room")
    mesh.from_pydata([tuple(v) for v in sc["vertices"]], [], [tuple(t) for t in sc["triangles"]])
    mesh.update()
    obj = bpy.data.objects.new("room", mesh)
    scene.collection.objects.link(obj)
    for i, m in enumerate(sc["materials"]):
        obj.data.materials.append(bsdf_material("object%d" % i, m))
    slot_of_triangle = list(sc["object_of_triangle"])
    for k, e in enumerate(sc.get("emitters", [])):
        t = e["triangle"]
        obj.data.materials.append(bsdf_material("emitter%d" % k, sc["materials"][slot_of_triangle[t]], e["radiance"]))
        slot_of_triangle[t] = len(sc["materials"]) + k
    for poly, slot in zip(mesh.polygons, slot_of_triangle):
        poly.material_index = slot
        poly.use_smooth = False

    # Camera: our c2w is OpenCV (x right, y down, z forward); Blender cameras look down -z with y up.
    c2w = np.array(cam["c2w"], dtype=np.float64).reshape(4, 4) @ np.diag([1.0, -1.0, -1.0, 1.0])
    cd = bpy.data.cameras.new("cam")
    cd.sensor_fit = "HORIZONTAL"
    cd.sensor_width = 36.0
    cd.lens = cam["fx"] * 36.0 / W
    cd.shift_x = (W / 2 - cam["cx"]) / W
    cd.shift_y = (cam["cy"] - H / 2) / W
    cd.clip_start = 1e-3
    cd.clip_end = 1e4
    co = bpy.data.objects.new("cam", cd)
    scene.collection.objects.link(co)
    import mathutils
    co.matrix_world = mathutils.Matrix(c2w.tolist())
    scene.camera = co
    return scene


def render(scene, spp, path):
    scene.cycles.samples = spp
    scene.render.filepath = path
    t0 = time.time()
    bpy.ops.render.render(write_still=True)
    return time.time() - t0


def load_exr(path, W, H):
    img = bpy.data.images.load(path)
    img.colorspace_settings.name = "Non-Color"
    px = np.array(img.pixels[:], dtype=np.float64).reshape(img.size[1], img.size[0], img.channels)
    return px[::-1, :, :3]  # Blender stores the bottom row first


def main():
    a = parse_args()
    os.makedirs(a.out, exist_ok=True)
    t_iif = run_iif(a, 1, "iif.exr")
    run_iif(a, 2, "iif_seed2.exr")
    with open(os.path.join(a.out, "scene.json")) as f:
        sc = json.load(f)
    W, H = sc["camera"]["width"], sc["camera"]["height"]
    scene = build_scene(sc, a)
    render(scene, 1, os.path.join(a.out, "cycles_1spp.exr"))  # warm-up: kernels, BVH
    t1 = render(scene, 1, os.path.join(a.out, "cycles_1spp.exr"))
    tn = render(scene, a.spp, os.path.join(a.out, "cycles.exr"))
    cycles_sps = W * H * (a.spp - 1) / max(tn - t1, 1e-9)
    cycles_sps_total = W * H * a.spp / tn

    ours = load_exr(os.path.join(a.out, "iif.exr"), W, H)
    ours2 = load_exr(os.path.join(a.out, "iif_seed2.exr"), W, H)
    cyc = load_exr(os.path.join(a.out, "cycles.exr"), W, H)

    def rmse(x, y):
        return float(np.sqrt(np.mean((x - y) ** 2)))

    def blocks(x, b=8):
        h, w = (H // b) * b, (W // b) * b
        return x[:h, :w].reshape(h // b, b, w // b, b, 3).mean(axis=(1, 3))

    rel_block = (blocks(cyc) - blocks(ours)) / np.maximum(blocks(ours), 1e-3)
    result = {
        "materials": a.materials, "width": W, "height": H, "spp": a.spp, "depth": a.depth, "threads": a.threads,
        "iif_samples_per_s": t_iif["samples_per_second"], "cycles_samples_per_s": cycles_sps,
        "cycles_samples_per_s_incl_sync": cycles_sps_total, "cycles_seconds": tn,
        "mean_iif": float(ours.mean()), "mean_cycles": float(cyc.mean()),
        "relative_mean_difference": float(cyc.mean() / ours.mean() - 1),
        "rmse_iif_cycles": rmse(ours, cyc), "rmse_iif_seed1_seed2": rmse(ours, ours2),
        "block8_relative_difference_median": float(np.median(np.abs(rel_block))),
        "block8_relative_difference_p90": float(np.percentile(np.abs(rel_block), 90)),
    }
    with open(os.path.join(a.out, "comparison.json"), "w") as f:
        json.dump(result, f, indent=1)
    print("CYCLES_COMPARE " + json.dumps(result), flush=True)


main()
