#!/usr/bin/env bash
# Installs what is missing, then configures and builds facecap in build/ (Release, -j2).
# Extra arguments go to CMake's configure step, e.g. -DFACECAP_BUILD_STUDIO=OFF.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DFACECAP_PRECOMPILE_HEADERS="$(bash scripts/precompile-headers.sh)" \
  "$@" >/dev/null
cmake --build build -j2
