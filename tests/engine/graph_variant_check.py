#!/usr/bin/env python3
"""A graph written as a variant of another (graphs/ablations/iif_refined_poses.json of graphs/iif.json)
must stay one: every node of the base is in the variant with the same type and parameters, and
an input or a graph output may differ only by reading one of the variant's own new nodes. Copies drift apart
silently otherwise (the COLMAP change moved iif.json to scene.load and not the copy, so the two
stopped sharing a cache). Both now include their shared stages from graphs/parts/; what is left
written out twice (the evaluation and export nodes, which read the variant's own materials) this
check keeps in step. Graphs with includes are compared as expanded by `IIF validate --expand`:
node by node, as the engine builds them.

    graph_variant_check.py [--iif IIF] BASE.json VARIANT.json
"""
import json
import subprocess
import sys


def load(path, iif):
    with open(path) as f:
        doc = json.load(f)
    if not any("graph" in n for n in doc.get("nodes", [])):
        return doc
    if not iif:
        sys.exit("graph_variant_check: %s includes graphs: give --iif IIF to expand them" % path)
    out = subprocess.run([iif, "validate", "--expand", path], check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def main(base_path, variant_path, iif=None):
    base_doc, variant_doc = load(base_path, iif), load(variant_path, iif)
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
    args = sys.argv[1:]
    iif = None
    if args[:1] == ["--iif"] and len(args) >= 2:
        iif, args = args[1], args[2:]
    if len(args) != 2:
        sys.exit(__doc__)
    sys.exit(main(args[0], args[1], iif))
