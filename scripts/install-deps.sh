#!/usr/bin/env bash
# Installs every Debian package iif needs to build, test and benchmark. Idempotent: packages
# already present are skipped by apt-get. Used by .ci/run and by the README's commands.
#   install-deps.sh          everything (.ci/run, scripts/test.sh)
#   install-deps.sh --demo   only what building `iif` and running the demo need (scripts/demo.sh):
#                            not the reference Python stack, Blender, COLMAP or Slurm, which are
#                            most of the download on a fresh machine
set -euo pipefail
packages=(
  build-essential cmake ninja-build ccache pkg-config git
  libembree-dev libopenimageio-dev openimageio-tools libopenexr-dev libopencolorio-dev
  nlohmann-json3-dev libtbb-dev libtinyobjloader-dev libtinygltf-dev
  libgtest-dev libgmock-dev libbenchmark-dev  # small; CMake's default configuration looks for them
)
case "${1:-}" in
  --demo) ;;
  "") packages+=(
        python3-numpy python3-torch python3-skimage python3-openimageio  # reference implementations in tests and benchmarks
        slurm-wlm munge  # a one-node cluster for the Slurm tests, scripts/slurm-local.sh
        blender  # Cycles (CPU, headless) renders the benchmark family, bench/cycles/; Debian's package has no Recommends
        colmap   # structure from motion (CPU SIFT) for the COLMAP pose study and its test, bench/scene/colmap_pose_study.sh
      ) ;;
  *) echo "install-deps: unknown option '$1' (expected nothing or --demo)" >&2; exit 2 ;;
esac
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install-deps: installed ${missing[*]}"
