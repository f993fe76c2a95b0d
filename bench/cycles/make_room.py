"""Renders one benchmark room with Blender Cycles (CPU) into raw multilayer EXRs.

    blender -b --factory-startup -P bench/cycles/make_room.py -- --spec SPEC.json --out DIR [--threads N]

SPEC.json is rooms.resolve(name) (family.py writes it). Output in DIR:
  scene.obj               one `o <name>` group per object, in object-index order (shell first): the very
                          triangles Cycles renders (world space, flat shaded)
  train/transforms.json   camera_angle_x and per view the c2w in the FIPT convention (x left, y up, z forward)
  raw/{i:03d}_beauty.exr  Combined (radiance), Emit, and the AOVs BaseCol / Roughness / Metallic, all
                          box-filtered (width 1 pixel) averages over the spp samples
  raw/{i:03d}_id.exr      IndexOB at the pixel centre (1 sample, filter width 0.01: Cycles writes the id
                          of the first sample only, so the filter is shrunk to put it at the centre);
                          pass index = object index + 1, 0 = nothing hit
  raw/render.json         object names, emitters, per-view render seconds, Blender version
to_iif.py turns these into the IIF layout. Materials: one Principled BSDF per object whose inputs
come from the room's constants / procedural textures of the object-space (= world) position; the
same sockets feed the AOV outputs, so the ground truth is exactly what the BSDF was given. Emitters:
the Principled BSDF's emission on the emitting faces only, one-sided (zero on back faces), so the
radiance leaving the front face is the spec's radiance, as our renderer assumes.
"""
import argparse
import json
import math
import os
import sys
import time

import bpy
import mathutils

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import geometry  # noqa: E402
import rooms  # noqa: E402


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    ap = argparse.ArgumentParser()
    ap.add_argument("--spec", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--threads", type=int, default=2)
    return ap.parse_args(argv)


def setup_render(scene, spec, threads):
    r = spec["render"]
    scene.render.engine = "CYCLES"
    cy = scene.cycles
    cy.device = "CPU"
    cy.use_adaptive_sampling = False
    cy.use_denoising = False
    b = r["max_bounces"]
    cy.max_bounces = cy.diffuse_bounces = cy.glossy_bounces = cy.transmission_bounces = b
    cy.volume_bounces = 0
    cy.transparent_max_bounces = 0
    cy.sample_clamp_direct = 0.0  # unbiased: no firefly clamp, no glossy blur
    cy.sample_clamp_indirect = 0.0
    cy.blur_glossy = 0.0
    cy.caustics_reflective = True
    cy.caustics_refractive = True
    cy.pixel_filter_type = "BOX"
    cy.filter_width = 1.0
    scene.render.resolution_x, scene.render.resolution_y = r["width"], r["height"]
    scene.render.resolution_percentage = 100
    scene.render.threads_mode = "FIXED"
    scene.render.threads = threads
    scene.render.film_transparent = False
    scene.render.image_settings.file_format = "OPEN_EXR_MULTILAYER"
    scene.render.image_settings.color_depth = "32"
    scene.render.image_settings.exr_codec = "ZIP"
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    world = bpy.data.worlds.new("black")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Color"].default_value = (0, 0, 0, 1)
    scene.world = world
    vl = scene.view_layers[0]
    vl.use_pass_emit = True
    vl.use_pass_object_index = True
    for name, kind in (("BaseCol", "COLOR"), ("Roughness", "VALUE"), ("Metallic", "VALUE")):
        aov = vl.aovs.add()
        aov.name = name
        aov.type = kind


class MaterialBuilder:
    """One node tree per (object, emitting or not)."""

    def __init__(self, nt):
        self.nt = nt
        self.coords = None

    def node(self, kind, **props):
        n = self.nt.nodes.new(kind)
        for k, v in props.items():
            setattr(n, k, v)
        return n

    def vector(self, axes):
        if self.coords is None:
            self.coords = self.node("ShaderNodeTexCoord").outputs["Object"]
        if axes in (None, "xy"):
            return self.coords
        sep = self.node("ShaderNodeSeparateXYZ")
        self.nt.links.new(self.coords, sep.inputs[0])
        comb = self.node("ShaderNodeCombineXYZ")
        order = [ "xyz".index(a) for a in axes] + [i for i in range(3) if "xyz"[i] not in axes]
        for dst, src in enumerate(order):
            self.nt.links.new(sep.outputs[src], comb.inputs[dst])
        return comb.outputs[0]

    def factor(self, t):
        """The texture's mixing factor in [0, 1] (None for brick, which mixes its own colours)."""
        kind = t["tex"]
        vec = self.vector(t.get("axes"))
        if kind == "checker":
            n = self.node("ShaderNodeTexChecker")
            n.inputs["Scale"].default_value = t["scale"]
            self.nt.links.new(vec, n.inputs["Vector"])
            return n.outputs["Fac"]
        if kind == "noise":
            n = self.node("ShaderNodeTexNoise")
            n.inputs["Scale"].default_value = t["scale"]
            n.inputs["Detail"].default_value = t.get("detail", 2.0)
            self.nt.links.new(vec, n.inputs["Vector"])
            # noise Fac clusters around 0.5: stretch 0.3..0.7 to 0..1 (clamped) for visible contrast
            m = self.node("ShaderNodeMapRange", clamp=True)
            self.nt.links.new(n.outputs["Fac"], m.inputs[0])
            m.inputs[1].default_value, m.inputs[2].default_value = 0.3, 0.7
            m.inputs[3].default_value, m.inputs[4].default_value = 0.0, 1.0
            return m.outputs[0]
        if kind in ("wave", "rings"):
            n = self.node("ShaderNodeTexWave", wave_type="BANDS" if kind == "wave" else "RINGS")
            n.inputs["Scale"].default_value = t["scale"]
            n.inputs["Distortion"].default_value = t.get("distortion", 0.0)
            n.inputs["Detail"].default_value = 2.0
            self.nt.links.new(vec, n.inputs["Vector"])
            return n.outputs["Fac"]
        raise ValueError("unknown texture '%s'" % kind)

    def color(self, spec):
        if isinstance(spec, list):
            rgb = self.node("ShaderNodeRGB")
            rgb.outputs[0].default_value = (*spec, 1.0)
            return rgb.outputs[0]
        if spec["tex"] == "brick":
            n = self.node("ShaderNodeTexBrick")
            n.inputs["Scale"].default_value = spec["scale"]
            n.inputs["Color1"].default_value = (*spec["a"], 1.0)
            n.inputs["Color2"].default_value = (*spec["b"], 1.0)
            n.inputs["Mortar"].default_value = (*spec["mortar"], 1.0)
            self.nt.links.new(self.vector(spec.get("axes")), n.inputs["Vector"])
            return n.outputs["Color"]
        mix = self.node("ShaderNodeMixRGB", blend_type="MIX")
        self.nt.links.new(self.factor(spec), mix.inputs["Fac"])
        mix.inputs["Color1"].default_value = (*spec["a"], 1.0)
        mix.inputs["Color2"].default_value = (*spec["b"], 1.0)
        return mix.outputs[0]

    def value(self, spec):
        if isinstance(spec, (int, float)):
            v = self.node("ShaderNodeValue")
            v.outputs[0].default_value = float(spec)
            return v.outputs[0]
        m = self.node("ShaderNodeMapRange", clamp=True)
        self.nt.links.new(self.factor(spec), m.inputs[0])
        m.inputs[1].default_value, m.inputs[2].default_value = 0.0, 1.0
        m.inputs[3].default_value, m.inputs[4].default_value = spec["a"], spec["b"]
        return m.outputs[0]


def make_material(name, m, radiance=None):
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nt = mat.node_tree
    for n in list(nt.nodes):
        nt.nodes.remove(n)
    mb = MaterialBuilder(nt)
    base, rough, metal = mb.color(m["base"]), mb.value(m["roughness"]), mb.value(m["metallic"])
    bsdf = mb.node("ShaderNodeBsdfPrincipled", distribution="GGX")
    nt.links.new(base, bsdf.inputs["Base Color"])
    nt.links.new(rough, bsdf.inputs["Roughness"])
    nt.links.new(metal, bsdf.inputs["Metallic"])
    bsdf.inputs["Specular"].default_value = m.get("specular", 0.5)
    bsdf.inputs["Specular Tint"].default_value = 0.0
    bsdf.inputs["Sheen"].default_value = 0.0
    bsdf.inputs["Clearcoat"].default_value = 0.0
    if radiance is not None:
        # one-sided: emission x (1 - backfacing)
        geo = mb.node("ShaderNodeNewGeometry")
        mix = mb.node("ShaderNodeMixRGB", blend_type="MIX")
        nt.links.new(geo.outputs["Backfacing"], mix.inputs["Fac"])
        mix.inputs["Color1"].default_value = (*radiance, 1.0)
        mix.inputs["Color2"].default_value = (0.0, 0.0, 0.0, 1.0)
        nt.links.new(mix.outputs[0], bsdf.inputs["Emission"])
        bsdf.inputs["Emission Strength"].default_value = 1.0
    out = mb.node("ShaderNodeOutputMaterial")
    nt.links.new(bsdf.outputs[0], out.inputs["Surface"])
    for aov_name, sock, port in (("BaseCol", base, "Color"), ("Roughness", rough, "Value"), ("Metallic", metal, "Value")):
        a = mb.node("ShaderNodeOutputAOV")
        a.name = aov_name  # Blender 3.4: the AOV is chosen by the node's `name` (aov_name came in 4.x)
        nt.links.new(sock, a.inputs[port])
    return mat


def build_objects(scene, spec):
    shell = geometry.shell(spec["size"])
    table = rooms.object_table(spec)
    out = []
    for index, (name, shape, m, em, _t) in enumerate(table):
        verts, tris, parts = shell[name] if shape is None else geometry.build(shape)
        mesh = bpy.data.meshes.new(name)
        mesh.from_pydata([tuple(v) for v in verts], [], [tuple(t) for t in tris])
        mesh.update()
        obj = bpy.data.objects.new(name, mesh)
        scene.collection.objects.link(obj)
        obj.pass_index = index + 1
        mesh.materials.append(make_material(name, m))
        if em:
            mesh.materials.append(make_material(name + "_emitting", m, em["radiance"]))
        faces = set(em["faces"]) if em else set()
        emitting_triangles = 0
        for poly, part in zip(mesh.polygons, parts):
            hit = "all" in faces or part in faces
            poly.material_index = 1 if hit else 0
            poly.use_smooth = False
            emitting_triangles += hit
        if em and emitting_triangles == 0:
            raise ValueError("%s: emit faces %s match none of its parts" % (name, sorted(faces)))
        out.append((name, verts, tris, em, emitting_triangles, [i for i, p in enumerate(parts)
                                                                if "all" in faces or p in faces], m))
    return out


def write_obj(path, objects):
    lines = ["# iif Cycles benchmark room: one `o` group per object; object id = group order"]
    base = 1
    for name, verts, tris, *_rest in objects:
        lines.append("o " + name)
        lines += ["v %.6f %.6f %.6f" % tuple(v) for v in verts]
        lines += ["f %d %d %d" % (t[0] + base, t[1] + base, t[2] + base) for t in tris]
        base += len(verts)
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def camera_matrix(c):
    """Blender camera-to-world (x right, y up, looking down -z) of a hand-held pose."""
    yaw, pitch, roll = (math.radians(c[k]) for k in ("yaw_deg", "pitch_deg", "roll_deg"))
    f = mathutils.Vector((math.cos(pitch) * math.cos(yaw), math.cos(pitch) * math.sin(yaw), math.sin(pitch)))
    right = f.cross(mathutils.Vector((0, 0, 1))).normalized()
    up = right.cross(f)
    right, up = right * math.cos(roll) + up * math.sin(roll), up * math.cos(roll) - right * math.sin(roll)
    m = mathutils.Matrix.Identity(4)
    for i in range(3):
        m[i][0], m[i][1], m[i][2], m[i][3] = right[i], up[i], -f[i], c["position"][i]
    return m


def main():
    a = parse_args()
    with open(a.spec) as f:
        spec = json.load(f)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    setup_render(scene, spec, a.threads)
    objects = build_objects(scene, spec)
    os.makedirs(os.path.join(a.out, "raw"), exist_ok=True)
    os.makedirs(os.path.join(a.out, "train"), exist_ok=True)
    write_obj(os.path.join(a.out, "scene.obj"), objects)

    r = spec["render"]
    W = r["width"]
    cd = bpy.data.cameras.new("camera")
    cd.sensor_fit = "HORIZONTAL"
    cd.sensor_width = 36.0
    cd.lens = 0.5 * 36.0 / math.tan(0.5 * math.radians(r["fov_x_deg"]))
    cd.clip_start, cd.clip_end = 1e-3, 1e3
    cam = bpy.data.objects.new("camera", cd)
    scene.collection.objects.link(cam)
    scene.camera = cam
    frames, seconds = [], []
    flip = mathutils.Matrix.Diagonal((-1.0, 1.0, -1.0, 1.0))  # Blender camera axes -> FIPT (x left, y up, z forward)
    cy = scene.cycles
    for v, c in enumerate(spec["cameras"]):
        name = "%03d_0001" % v
        m = camera_matrix(c)
        cam.matrix_world = m
        cy.samples, cy.filter_width, cy.seed = r["spp"], 1.0, v
        cy.max_bounces = r["max_bounces"]
        scene.render.filepath = os.path.join(a.out, "raw", name + "_beauty.exr")
        t0 = time.time()
        bpy.ops.render.render(write_still=True)
        seconds.append(time.time() - t0)
        if v % r["reference_stride"] == 0:
            # the re-render ceiling (graphs/rerender_ceiling.json): the same view again, seeded
            # independently, at the evaluation's sample count
            cy.samples, cy.seed = r["reference_spp"], v + 100003
            scene.render.filepath = os.path.join(a.out, "raw", name + "_reference.exr")
            bpy.ops.render.render(write_still=True)
        cy.samples, cy.filter_width, cy.max_bounces = 1, 0.01, 0
        scene.render.filepath = os.path.join(a.out, "raw", name + "_id.exr")
        bpy.ops.render.render(write_still=True)
        fm = m @ flip
        frames.append({"file_path": "Image/" + name, "transform_matrix": [list(row) for row in fm]})
        print("CYCLES_VIEW %d/%d %.1f s" % (v + 1, len(spec["cameras"]), seconds[-1]), flush=True)
    with open(os.path.join(a.out, "train", "transforms.json"), "w") as f:
        json.dump({"camera_angle_x": math.radians(r["fov_x_deg"]), "frames": frames}, f, indent=1)
    meta = {
        "room": spec["name"], "split": spec["split"], "blender": bpy.app.version_string,
        "object_names": [o[0] for o in objects],
        "emitters": [{"object": i, "name": o[0], "radiance": o[3]["radiance"], "faces": o[3]["faces"],
                      "emitting_triangles": o[4]} for i, o in enumerate(objects) if o[3]],
        "triangles": sum(len(o[2]) for o in objects),
        "render_seconds": seconds, "threads": a.threads,
    }
    with open(os.path.join(a.out, "raw", "render.json"), "w") as f:
        json.dump(meta, f, indent=1)
    # Constant materials and the emitting triangles (global OBJ order), for our own renderer.
    def constant(m):
        ok = isinstance(m["base"], list) and all(isinstance(m[k], (int, float)) for k in ("roughness", "metallic"))
        return {"base": m["base"], "roughness": m["roughness"], "metallic": m["metallic"],
                "specular": m.get("specular", 0.5)} if ok else None
    first, emitters = 0, []
    for o in objects:
        if o[3]:
            emitters.append({"object": o[0], "radiance": o[3]["radiance"], "triangles": [first + i for i in o[5]]})
        first += len(o[2])
    with open(os.path.join(a.out, "raw", "materials.json"), "w") as f:
        json.dump({"objects": [constant(o[6]) for o in objects], "emitters": emitters, "triangles": first}, f, indent=1)


main()
