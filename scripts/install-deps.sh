#!/usr/bin/env bash
# Installs the Debian packages facecap needs to build, run and test. Idempotent: it only calls
# apt-get when a package is missing, and runs `apt-get update` at most once.
# --test-tools adds what only the tests use: Blender (and the numpy its glTF importer needs), to
# check that Blender imports and plays facecap's .glb exports, and xdotool, whose X events drive
# the studio's mouse interactions under Xvfb; clang with its runtime libraries (libFuzzer,
# AddressSanitizer, UndefinedBehaviorSanitizer) for scripts/sanitize.sh; liblo's oscdump, a real
# OSC receiver for the stream tests; clang-format, with which the layout test checks every source;
# node and npm, which fetch Khronos' glTF validator (npm gltf-validator) into the build folder.
set -euo pipefail

PACKAGES=(
  cmake g++ make pkg-config
  libopencv-dev libglfw3-dev libglm-dev libdc1394-dev libeigen3-dev
  libimgui-dev libopenmesh-dev libgtest-dev libgmock-dev libbenchmark-dev nlohmann-json3-dev
  libtinygltf-dev libstb-dev ccache liblo-dev
  xvfb xauth libgl1-mesa-dri libgl-dev
)
if [ "${1:-}" = "--test-tools" ]; then
  PACKAGES+=(blender python3-numpy xdotool clang libclang-rt-dev clang-format liblo-tools)
  # node and npm: Debian's only where the machine has none (a node of its own conflicts with them).
  command -v node >/dev/null 2>&1 || PACKAGES+=(nodejs)
  command -v npm >/dev/null 2>&1 || PACKAGES+=(npm)
fi

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "facecap: installing missing Debian packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
