#!/usr/bin/env python3
"""The include floors of the domain code (docs/architecture.md, 'Floors'), enforced.

Reads the floor order from nodes/floors.json and fails, one line per violation, when
  - a file in nodes/<area>/ includes a header of an area above it (or beside it on its floor);
  - engine/ includes any area (the engine knows no domain code);
  - cli/ includes an engine-internal header (engine/src/*.h: not the SDK);
  - plugins/ include anything but the installed SDK (iif/...), the headers of its domain component
    (nodes/domain_sdk.json), system headers and their own files;
  - a header of the domain component includes a project header outside the SDK and that list
    (the component installs exactly the list, so it must be closed under #include);
  - nodes/<area>/CMakeLists.txt builds a source file of another area's folder;
  - a library defined in nodes/<area>/CMakeLists.txt (or a test there) links a library of an
    area above it;
  - nodes/CMakeLists.txt adds the areas in another order than the floors' (or misses one).
Violations listed in floors.json's "allow" pass; an allow entry that matches nothing fails, so
the list only shrinks.

  include_floors_check.py [--root REPO]   check the repository (default: two folders up)
  include_floors_check.py --self-test     check that the check fails on a small tree that breaks it
"""
import argparse
import json
import os
import re
import sys
import tempfile

SOURCE_EXTENSIONS = (".h", ".hpp", ".cpp", ".cc", ".c", ".inc")
INCLUDE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]')
SDK = "iif"  # the engine's public headers: engine/include/iif/
# Targets that gather every area on purpose (the node registry), and non-domain helpers.
AGGREGATE_TARGETS = {"iif_nodes", "iif_nodes_whole", "iif::nodes_whole"}


def load_floors(root):
    """(floor index per area, the order as text, the allow list) from nodes/floors.json."""
    with open(os.path.join(root, "nodes", "floors.json")) as f:
        data = json.load(f)
    level = {}
    for i, floor in enumerate(data["floors"]):
        for area in [floor] if isinstance(floor, str) else floor:
            if area in level:
                raise SystemExit(f"nodes/floors.json: area {area} is on two floors")
            level[area] = i
    order = " < ".join(f if isinstance(f, str) else "{" + ", ".join(f) + "}" for f in data["floors"])
    return level, "engine < " + order, data.get("allow", [])


def load_domain_headers(root, level):
    """The headers of the SDK's domain component (nodes/domain_sdk.json), and the violations
    of its closure: a listed header that is missing, or includes a project header not listed."""
    path = os.path.join(root, "nodes", "domain_sdk.json")
    if not os.path.exists(path):
        return set(), []
    with open(path) as f:
        headers = json.load(f)["headers"]
    found = []
    for header in headers:
        file = os.path.join(root, "nodes", header)
        rel = os.path.relpath(file, root)
        if not os.path.exists(file):
            found.append(("nodes/domain_sdk.json", "domain", header,
                          f"nodes/domain_sdk.json: header {header} does not exist (nodes/{header})"))
            continue
        for number, quote, name in includes(file):
            project = quote == '"' or name.split("/")[0] in level  # a system header (<vector>) is fine
            if name.startswith(SDK + "/") or name in headers or not project:
                continue
            found.append((rel, "domain", name,
                          f"{rel}:{number}: {header} is in the SDK's domain component (nodes/domain_sdk.json) but "
                          f"includes {name}, which is not: list it there too, or drop the include"))
    return set(headers), found


def source_files(folder):
    for dirpath, dirnames, filenames in os.walk(folder):
        dirnames[:] = sorted(d for d in dirnames if not d.startswith("."))
        for name in sorted(filenames):
            if name.endswith(SOURCE_EXTENSIONS):
                yield os.path.join(dirpath, name)


def includes(path):
    """(line number, '<' or '"', included path) for each #include of a file."""
    with open(path, errors="replace") as f:
        for number, line in enumerate(f, 1):
            m = INCLUDE.match(line)
            if m:
                yield number, m.group(1), m.group(2)


def area_of(root, path):
    """The area folder a path lies in (nodes/<area>/...), or None."""
    rel = os.path.relpath(path, root).split(os.sep)
    return rel[1] if len(rel) > 2 and rel[0] == "nodes" else None


def included_area(root, file, quote, name, level):
    """The area an include names: a relative path that exists beside the file is resolved,
    otherwise the first folder of the path when it is an area. None for the SDK, same-folder
    headers and anything outside the project."""
    if quote == '"':
        beside = os.path.normpath(os.path.join(os.path.dirname(file), name))
        if os.path.exists(beside):
            return area_of(root, beside)
    first = name.split("/")[0]
    return first if "/" in name and first in level else None


def check_includes(root, level, order):
    found = []  # (file, kind, what, message)
    nodes = os.path.join(root, "nodes")
    for file in source_files(nodes):
        area = area_of(root, file)
        rel = os.path.relpath(file, root)
        if area is None:
            continue  # nodes/builtin.cpp: the iif_nodes anchor, above every area
        if area not in level:
            found.append((rel, "area", area, f"{rel}:1: folder nodes/{area}/ is not on any floor (add it to nodes/floors.json)"))
            continue
        for number, quote, name in includes(file):
            target = included_area(root, file, quote, name, level)
            if target is None or target == area:
                continue
            if level[target] > level[area]:
                where = "which is above it"
            elif level[target] == level[area]:
                where = "which shares its floor (areas side by side include neither way)"
            else:
                continue
            found.append((rel, "include", name,
                          f"{rel}:{number}: area {area} includes {name}, {where} (floors: {order})"))
    engine_internal = set()
    engine_src = os.path.join(root, "engine", "src")
    if os.path.isdir(engine_src):
        engine_internal = {n for n in os.listdir(engine_src) if n.endswith((".h", ".inc"))}
    for file in source_files(os.path.join(root, "engine")):
        rel = os.path.relpath(file, root)
        for number, quote, name in includes(file):
            target = included_area(root, file, quote, name, level)
            if target is not None:
                found.append((rel, "include", name,
                              f"{rel}:{number}: the engine includes {name}: the engine is below every area (floors: {order})"))
    for file in source_files(os.path.join(root, "cli")):
        rel = os.path.relpath(file, root)
        for number, quote, name in includes(file):
            beside = os.path.join(os.path.dirname(file), name)
            internal = os.path.basename(name) in engine_internal and not os.path.exists(beside)
            if internal or "engine/src/" in name:
                found.append((rel, "include", name,
                              f"{rel}:{number}: cli includes {name}, an engine-internal header: cli may use the SDK (iif/...) and the areas"))
    domain_headers, domain_found = load_domain_headers(root, level)
    found += domain_found
    for file in source_files(os.path.join(root, "plugins")):
        rel = os.path.relpath(file, root)
        for number, quote, name in includes(file):
            if name.startswith(SDK + "/") or name in domain_headers:
                continue
            beside = os.path.exists(os.path.join(os.path.dirname(file), name))
            project = included_area(root, file, quote, name, level) is not None or "engine/" in name \
                or os.path.basename(name) in engine_internal
            if project or (quote == '"' and not beside):
                found.append((rel, "include", name,
                              f"{rel}:{number}: plugin includes {name}: plugins build against the installed SDK only "
                              "(iif/... and the domain headers of nodes/domain_sdk.json)"))
    return found


def cmake_commands(text):
    """(command name, argument tokens, line of each token) of a CMakeLists.txt, comments removed."""
    text = re.sub(r"#[^\n]*", lambda m: " " * len(m.group(0)), text)
    for m in re.finditer(r"\b([A-Za-z_][A-Za-z0-9_]*)\s*\(", text):
        depth, i = 1, m.end()
        while i < len(text) and depth:
            depth += {"(": 1, ")": -1}.get(text[i], 0)
            i += 1
        args = []
        for t in re.finditer(r'"[^"]*"|[^\s()"]+', text[m.end():i - 1]):
            args.append((t.group(0).strip('"'), text.count("\n", 0, m.end() + t.start()) + 1))
        yield m.group(1), args


def check_cmake(root, level, order):
    found = []
    lists = {}
    for area in sorted(level):
        path = os.path.join(root, "nodes", area, "CMakeLists.txt")
        if os.path.exists(path):
            with open(path) as f:
                lists[area] = list(cmake_commands(f.read()))
    owner = {}  # library -> area that defines it
    for area, commands in lists.items():
        for name, args in commands:
            if name == "add_library" and args:
                owner[args[0][0]] = area
    for area, commands in lists.items():
        rel = f"nodes/{area}/CMakeLists.txt"
        folder = os.path.join(root, "nodes", area)
        for name, args in commands:
            for token, line in args:
                if not token.endswith(SOURCE_EXTENSIONS) or "$<" in token:
                    continue
                path = token.replace("${CMAKE_CURRENT_SOURCE_DIR}", folder).replace("${CMAKE_SOURCE_DIR}", root)
                path = os.path.normpath(os.path.join(folder, path))
                other = area_of(root, path)
                if other is not None and other != area:
                    built = os.path.relpath(path, root)
                    found.append((rel, "builds", built,
                                  f"{rel}:{line}: area {area} builds {built}, a file of area {other} (each area's CMakeLists builds its own folder)"))
            linked = []
            if name == "target_link_libraries" and args and owner.get(args[0][0]) == area:
                linked = args[1:]
            elif name == "iif_add_test":
                tokens = [t for t, _ in args]
                if "LIBS" in tokens:
                    start = tokens.index("LIBS") + 1
                    end = next((k for k in range(start, len(tokens)) if tokens[k] in ("SOURCES", "LABELS")), len(tokens))
                    linked = args[start:end]
            for lib, line in linked:
                other = owner.get(lib)
                if lib in AGGREGATE_TARGETS or other is None or other == area:
                    continue
                if level[other] >= level[area]:
                    found.append((rel, "links", lib,
                                  f"{rel}:{line}: area {area} links {lib} of area {other}, which is not below it (floors: {order})"))
    return found


def check_subdirectory_order(root, level, order):
    """nodes/CMakeLists.txt's foreach(area ...) lists every area, lowest floor first, so that an
    area's if(TARGET ...) sees the areas below it."""
    path = os.path.join(root, "nodes", "CMakeLists.txt")
    if not os.path.exists(path):
        return []
    with open(path) as f:
        for name, args in cmake_commands(f.read()):
            if name == "foreach" and args and args[0][0] == "area":
                listed = [a for a, _ in args[1:]]
                line = args[0][1]
                ranks = [level.get(a, -1) for a in listed]
                if sorted(listed) != sorted(level) or ranks != sorted(ranks):
                    return [("nodes/CMakeLists.txt", "order", "foreach",
                             f"nodes/CMakeLists.txt:{line}: foreach(area {' '.join(listed)}) is not every area, lowest floor first (floors: {order})")]
    return []


def check(root):
    """Every violation not in the allow list, and every allow entry that matches nothing."""
    level, order, allow = load_floors(root)
    found = check_includes(root, level, order) + check_cmake(root, level, order) + \
        check_subdirectory_order(root, level, order)
    errors, used = [], set()
    for file, kind, what, message in found:
        hit = next((i for i, a in enumerate(allow) if a.get("file") == file and a.get(kind) == what), None)
        if hit is None:
            errors.append(message)
        else:
            used.add(hit)
    for i, a in enumerate(allow):
        if i not in used:
            errors.append(f"nodes/floors.json: allow entry {json.dumps({k: v for k, v in a.items() if k in ('file', 'include', 'builds', 'links')})} "
                          "matches no violation any more: remove it")
        elif not a.get("why"):
            errors.append(f"nodes/floors.json: allow entry for {a.get('file')} has no 'why'")
    return errors, len(found) - len(errors) + sum(1 for i in range(len(allow)) if i not in used)


def write(root, files):
    for rel, text in files.items():
        path = os.path.join(root, rel)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "w") as f:
            f.write(text)


def self_test():
    """The check on small trees: a clean one passes, each kind of break fails with its message."""
    floors = {"floors": ["low", ["mid_a", "mid_b"], "high"], "allow": []}
    base = {
        "nodes/low/a.h": '#include "iif/value.h"\n#include <vector>\n',
        "nodes/low/a.cpp": '#include "low/a.h"\n#include "a.h"\n',
        "nodes/mid_a/m.h": '#include "low/a.h"\n',
        "nodes/mid_b/n.h": '#include "low/a.h"\n',
        "nodes/high/b.h": '#include "low/a.h"\n#include "mid_a/m.h"\n#include "mid_b/n.h"\n',
        "nodes/low/CMakeLists.txt": "add_library(iif_low STATIC a.cpp)  # ../high/x.cpp in a comment\n",
        "nodes/high/CMakeLists.txt": "add_library(iif_high STATIC b.cpp)\ntarget_link_libraries(iif_high PUBLIC iif_low)\n",
        "nodes/CMakeLists.txt": "foreach(area low mid_b mid_a high)\n  add_subdirectory(${area})\nendforeach()\n",
        "engine/src/planner.h": "#pragma once\n",
        "engine/src/graph.cpp": '#include "planner.h"\n#include "iif/value.h"\n',
        "cli/main.cpp": '#include "high/b.h"\n#include "iif/graph.h"\n',
        "plugins/p/p.cpp": "#include <iif/plugin.h>\n#include <cmath>\n#include \"low/a.h\"\n",
        "nodes/domain_sdk.json": json.dumps({"headers": ["low/a.h"]}),
    }
    cases = [  # (name, files changed, allow list, text every error must show, or None: passes)
        ("clean tree", {}, [], None),
        ("upward include", {"nodes/low/bad.cpp": '\n#include "high/b.h"\n'}, [],
         "nodes/low/bad.cpp:2: area low includes high/b.h, which is above it (floors: engine < low < {mid_a, mid_b} < high)"),
        ("upward include, allowed", {"nodes/low/bad.cpp": '#include "high/b.h"\n'},
         [{"file": "nodes/low/bad.cpp", "include": "high/b.h", "why": "test"}], None),
        ("relative upward include", {"nodes/low/bad.cpp": '#include "../high/b.h"\n'}, [],
         "area low includes ../high/b.h, which is above it"),
        ("include beside on one floor", {"nodes/mid_a/bad.cpp": '#include "mid_b/n.h"\n'}, [],
         "area mid_a includes mid_b/n.h, which shares its floor"),
        ("stale allow entry", {}, [{"file": "nodes/low/a.cpp", "include": "high/b.h", "why": "gone"}],
         "matches no violation any more"),
        ("areas added out of floor order",
         {"nodes/CMakeLists.txt": "foreach(area mid_a low mid_b high)\n  add_subdirectory(${area})\nendforeach()\n"}, [],
         "nodes/CMakeLists.txt:1: foreach(area mid_a low mid_b high) is not every area, lowest floor first"),
        ("area not on a floor", {"nodes/extra/e.cpp": "\n"}, [], "folder nodes/extra/ is not on any floor"),
        ("engine includes an area", {"engine/src/bad.cpp": '#include "low/a.h"\n'}, [],
         "engine/src/bad.cpp:1: the engine includes low/a.h"),
        ("cli includes the engine's internals", {"cli/bad.cpp": '#include "planner.h"\n'}, [],
         "cli/bad.cpp:1: cli includes planner.h, an engine-internal header"),
        ("plugin includes an area", {"plugins/p/bad.cpp": '#include "mid_a/m.h"\n'}, [],
         "plugins/p/bad.cpp:1: plugin includes mid_a/m.h"),
        ("domain header includes one not listed",
         {"nodes/domain_sdk.json": json.dumps({"headers": ["low/a.h", "high/b.h"]})}, [],
         "high/b.h is in the SDK's domain component (nodes/domain_sdk.json) but includes mid_"),
        ("domain header missing", {"nodes/domain_sdk.json": json.dumps({"headers": ["low/a.h", "low/gone.h"]})}, [],
         "nodes/domain_sdk.json: header low/gone.h does not exist"),
        ("cmake builds another area's file",
         {"nodes/low/CMakeLists.txt": "add_library(iif_low STATIC a.cpp\n  ../high/x.cpp)\n"}, [],
         "nodes/low/CMakeLists.txt:2: area low builds nodes/high/x.cpp, a file of area high"),
        ("cmake builds another area's file by full path",
         {"nodes/low/CMakeLists.txt": "add_library(iif_low STATIC a.cpp)\niif_add_nodes(${CMAKE_SOURCE_DIR}/nodes/high/n.cpp)\n"}, [],
         "area low builds nodes/high/n.cpp"),
        ("library links upward",
         {"nodes/low/CMakeLists.txt": "add_library(iif_low STATIC a.cpp)\ntarget_link_libraries(iif_low PUBLIC iif_high)\n"}, [],
         "nodes/low/CMakeLists.txt:2: area low links iif_high of area high, which is not below it"),
        ("test links upward",
         {"nodes/low/CMakeLists.txt": "add_library(iif_low STATIC a.cpp)\niif_add_test(t SOURCES t.cpp LIBS iif_low iif_high)\n"}, [],
         "area low links iif_high of area high"),
    ]
    failed = 0
    for name, changes, allow, expect in cases:
        with tempfile.TemporaryDirectory() as root:
            write(root, {**base, **changes, "nodes/floors.json": json.dumps({**floors, "allow": allow})})
            errors, _ = check(root)
        ok = (not errors) if expect is None else (bool(errors) and all(expect in e for e in errors))
        print(f"{'ok  ' if ok else 'FAIL'} {name}" + ("" if ok else f": expected {expect!r}, got {errors}"))
        failed += not ok
    print(f"self-test: {len(cases) - failed} of {len(cases)} cases as expected")
    return 1 if failed else 0


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--root", default=os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")))
    parser.add_argument("--self-test", action="store_true")
    args = parser.parse_args()
    if args.self_test:
        return self_test()
    errors, allowed = check(args.root)
    for e in errors:
        print(e)
    level, order, _ = load_floors(args.root)
    print(f"include floors ({order}): {len(errors)} violation(s), {allowed} allowed in nodes/floors.json")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
