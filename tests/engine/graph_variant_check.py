#!/usr/bin/env python3
"""A graph written as a variant of another (graphs/iif_texel_refine.json of graphs/iif.json)
must stay one: every node of the base is in the variant with the same type and parameters, and
an input or a graph output may differ only by reading one of the variant's own new nodes. Copies drift apart
silently otherwise (the COLMAP change moved iif.json to scene.load and not the copy, so the two
stopped sharing a cache). Until graphs can include graphs (issue 16) this check keeps them in step.

    graph_variant_check.py BASE.json VARIANT.json
"""
import json
import sys


def load(path):
    with open(path) as f:
        return json.load(f)


def main(base_path, variant_path):
    base_doc, variant_doc = load(base_path), load(variant_path)
    base = {n["id"]: n for n in base_doc["nodes"]}
    variant = {n["id"]: n for n in variant_doc["nodes"]}
    new = set(variant) - set(base)
    errors = []
    for nid, b in base.items():
        v = variant.get(nid)
        if v is None:
            errors.append("node '%s' of %s is missing" % (nid, base_path))
            continue
        for key in ("type", "params"):
            if b.get(key) != v.get(key):
                errors.append("node '%s': %s differs (%s: %s, %s: %s)" %
                              (nid, key, base_path, json.dumps(b.get(key)), variant_path, json.dumps(v.get(key))))
        bi, vi = b.get("inputs", {}), v.get("inputs", {})
        for port in sorted(set(bi) | set(vi)):
            if bi.get(port) == vi.get(port):
                continue
            source = str(vi.get(port, "")).split(".")[0]
            if source not in new:
                errors.append("node '%s': input '%s' is %s in %s but %s in %s (only the variant's own nodes %s may replace a source)" %
                              (nid, port, json.dumps(bi.get(port)), base_path, json.dumps(vi.get(port)), variant_path, sorted(new)))
    bo, vo = base_doc.get("outputs", {}), variant_doc.get("outputs", {})
    for name, source in bo.items():
        if vo.get(name) != source and str(vo.get(name, "")).split(".")[0] not in new:
            errors.append("output '%s' is %s in %s but %s in %s" %
                          (name, json.dumps(source), base_path, json.dumps(vo.get(name)), variant_path))
    for e in errors:
        print("graph_variant_check: " + e, file=sys.stderr)
    if not errors:
        print("%s is %s plus %s" % (variant_path, base_path, ", ".join(sorted(new))))
    return 1 if errors else 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1], sys.argv[2]))
