"""Triangle meshes of the benchmark rooms' shapes (pure Python: imported by Blender and by the driver).

Every shape returns (vertices, triangles, parts): world-space vertex tuples, index triples, and one
part tag per triangle (a box's face "+x" ... "-z", a cylinder's "side" / "top" / "bottom", "all"),
so a room can put a second material (an emitting one) on some faces only. Triangles wind
counter-clockwise seen from outside (outward normals); the shell's quads face into the room.
The OBJ written for our loader and the mesh Cycles renders are the same lists, so the geometry
both renderers see is identical to the float.
"""
import math

BOX_FACES = {
    # tag: (axis, sign, the two other axes in an order that makes the quad counter-clockwise from outside)
    "+x": (0, 1, (1, 2)), "-x": (0, -1, (2, 1)),
    "+y": (1, 1, (2, 0)), "-y": (1, -1, (0, 2)),
    "+z": (2, 1, (0, 1)), "-z": (2, -1, (1, 0)),
}


def box(lo, hi, skip=()):
    """Axis-aligned box from corner lo to corner hi; faces named in `skip` are left out
    (a box standing on the floor has no bottom: it would be coplanar with the floor)."""
    verts, tris, parts = [], [], []
    for tag, (axis, sign, (a, b)) in BOX_FACES.items():
        if tag in skip:
            continue
        base = len(verts)
        for ua, ub in ((0, 0), (1, 0), (1, 1), (0, 1)):
            p = [0.0, 0.0, 0.0]
            p[axis] = hi[axis] if sign > 0 else lo[axis]
            p[a] = hi[a] if ua else lo[a]
            p[b] = hi[b] if ub else lo[b]
            verts.append(tuple(p))
        tris += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
        parts += [tag, tag]
    return verts, tris, parts


def quad(corner, edge_u, edge_v, tag="all"):
    """Parallelogram corner, corner + u, corner + u + v, corner + v; normal = u x v."""
    c = corner
    p = [tuple(c[i] + s * edge_u[i] + t * edge_v[i] for i in range(3)) for s, t in ((0, 0), (1, 0), (1, 1), (0, 1))]
    return p, [(0, 1, 2), (0, 2, 3)], [tag, tag]


def cylinder(center_bottom, radius, height, segments=24, caps=("top",)):
    """Vertical cylinder (z axis) with its bottom centre at center_bottom; caps: "top", "bottom"."""
    cx, cy, z0 = center_bottom
    z1 = z0 + height
    verts, tris, parts = [], [], []
    ring = [(cx + radius * math.cos(2 * math.pi * k / segments), cy + radius * math.sin(2 * math.pi * k / segments))
            for k in range(segments)]
    for x, y in ring:
        verts += [(x, y, z0), (x, y, z1)]
    for k in range(segments):
        a0, a1 = 2 * k, 2 * k + 1
        b0, b1 = 2 * ((k + 1) % segments), 2 * ((k + 1) % segments) + 1
        tris += [(a0, b0, b1), (a0, b1, a1)]
        parts += ["side", "side"]
    if "top" in caps:
        c = len(verts)
        verts.append((cx, cy, z1))
        for k in range(segments):
            tris.append((c, 2 * k + 1, 2 * ((k + 1) % segments) + 1))
            parts.append("top")
    if "bottom" in caps:
        c = len(verts)
        verts.append((cx, cy, z0))
        for k in range(segments):
            tris.append((c, 2 * ((k + 1) % segments), 2 * k))
            parts.append("bottom")
    return verts, tris, parts


def sphere(center, radius, rings=12, segments=24):
    """UV sphere, flat-shaded facets (both renderers then see the same normals)."""
    cx, cy, cz = center
    verts = [(cx, cy, cz + radius)]
    for i in range(1, rings):
        th = math.pi * i / rings
        for k in range(segments):
            ph = 2 * math.pi * k / segments
            verts.append((cx + radius * math.sin(th) * math.cos(ph), cy + radius * math.sin(th) * math.sin(ph),
                          cz + radius * math.cos(th)))
    verts.append((cx, cy, cz - radius))
    south = len(verts) - 1
    tris = []

    def ring_index(i, k):
        return 1 + (i - 1) * segments + (k % segments)

    for k in range(segments):
        tris.append((0, ring_index(1, k), ring_index(1, k + 1)))
    for i in range(1, rings - 1):
        for k in range(segments):
            a, b = ring_index(i, k), ring_index(i, k + 1)
            c, d = ring_index(i + 1, k), ring_index(i + 1, k + 1)
            tris += [(a, c, d), (a, d, b)]
    for k in range(segments):
        tris.append((ring_index(rings - 1, k), south, ring_index(rings - 1, k + 1)))
    return verts, tris, ["all"] * len(tris)


def shell(size):
    """The room's six inward-facing surfaces, as separate objects: name -> (verts, tris, parts)."""
    W, D, H = size
    return {
        "floor": quad((0, 0, 0), (W, 0, 0), (0, D, 0)),        # normal +z
        "ceiling": quad((0, 0, H), (0, D, 0), (W, 0, 0)),      # normal -z
        "wall_south": quad((0, 0, 0), (0, 0, H), (W, 0, 0)),   # y = 0, normal +y
        "wall_north": quad((0, D, 0), (W, 0, 0), (0, 0, H)),   # y = D, normal -y
        "wall_west": quad((0, 0, 0), (0, D, 0), (0, 0, H)),    # x = 0, normal +x
        "wall_east": quad((W, 0, 0), (0, 0, H), (0, D, 0)),    # x = W, normal -x
    }


def build(shape):
    """A room object's shape dict -> (verts, tris, parts)."""
    kind = shape["shape"]
    if kind == "box":
        return box(shape["lo"], shape["hi"], shape.get("skip", ()))
    if kind == "cylinder":
        return cylinder(shape["base"], shape["radius"], shape["height"], shape.get("segments", 24),
                        tuple(shape.get("caps", ("top",))))
    if kind == "sphere":
        return sphere(shape["center"], shape["radius"], shape.get("rings", 12), shape.get("segments", 24))
    if kind == "quad":
        return quad(shape["corner"], shape["u"], shape["v"])
    raise ValueError("unknown shape '%s'" % kind)


def footprint(shape):
    """(x0, y0, x1, y1, z1): the shape's floor footprint and top height (camera placement keeps clear of it)."""
    kind = shape["shape"]
    if kind == "box":
        return shape["lo"][0], shape["lo"][1], shape["hi"][0], shape["hi"][1], shape["hi"][2]
    if kind == "cylinder":
        (x, y, z), r = shape["base"], shape["radius"]
        return x - r, y - r, x + r, y + r, z + shape["height"]
    if kind == "sphere":
        (x, y, z), r = shape["center"], shape["radius"]
        return x - r, y - r, x + r, y + r, z + r
    if kind == "quad":
        pts = quad(shape["corner"], shape["u"], shape["v"])[0]
        return (min(p[0] for p in pts), min(p[1] for p in pts), max(p[0] for p in pts), max(p[1] for p in pts),
                max(p[2] for p in pts))
    raise ValueError("unknown shape '%s'" % kind)


def centroid(verts):
    n = float(len(verts))
    return tuple(sum(v[i] for v in verts) / n for i in range(3))
