#!/usr/bin/env bash
# The README's test command: installs what is missing, builds everything (tests and benchmarks,
# so neither can rot), and runs every test with ctest under Xvfb (the GUI tests need a display);
# then the sanitized build and the bounded fuzz runs (scripts/sanitize.sh; FACECAP_SANITIZE=0 skips).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh --test-tools
# Decided before the first build fills the compiler cache (scripts/precompile-headers.sh).
FACECAP_PRECOMPILE_HEADERS="$(bash scripts/precompile-headers.sh)"
export FACECAP_PRECOMPILE_HEADERS
bash scripts/build.sh -DFACECAP_BUILD_TESTS=ON -DFACECAP_BUILD_BENCH=ON
export LIBGL_ALWAYS_SOFTWARE=1
xvfb-run -a -s "-screen 0 1920x1080x24" ctest --test-dir build --output-on-failure -j2 "$@"
if [ "${FACECAP_SANITIZE:-1}" != 0 ]; then
  bash scripts/sanitize.sh
fi
