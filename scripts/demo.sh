#!/usr/bin/env bash
# Installs the Debian packages, builds iif and runs the main job: `iif demo` makes the
# synthetic demo scene (once, cached), runs graphs/iif.json on it and writes report.html.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
cmake -S . -B build -G Ninja
cmake --build build -j"$(nproc)"
build/bin/iif demo --out out/demo "$@"
