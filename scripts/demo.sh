#!/usr/bin/env bash
# Installs the Debian packages the demo needs (install-deps.sh --demo), builds iif and runs the main job: `iif demo` makes the
# synthetic demo scene (once, cached), runs graphs/iif.json on it and writes report.html.
# Only the `iif` target is built (its nodes are linked in): the tests and benchmarks, most of
# the 300-odd targets, are for ./scripts/test.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh --demo
cmake -S . -B build -G Ninja
cmake --build build -j"$(nproc)" --target iif
build/bin/iif demo --out out/demo "$@"
