#!/usr/bin/env bash
# The README's run command: installs what is missing, builds, and runs the studio on the bundled
# demo. With no display it runs the same pipeline headless and writes its outputs to out/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh -DFACECAP_BUILD_TESTS=OFF -DFACECAP_BUILD_BENCH=OFF
mkdir -p out
if [ -n "${DISPLAY:-}" ] && [ -z "${CI:-}" ]; then
  # The bundled demo: the synthetic subject's take performed on the default face.
  exec ./build/facecap --step Perform --markers synth --perform-run "$@"
fi
echo "facecap: no display: running headless, outputs in $(pwd)/out"
./build/facecap demo --out out/demo
xvfb-run -a -s "-screen 0 1920x1080x24" ./build/facecap --screenshot out/studio.png --size 1600x1000 \
  --step Perform --markers synth --perform-frame 18
echo "facecap: the demo's outputs: out/demo (anim.glb, curves.csv, markers.csv, setup.json, report.json);"
echo "         the studio playing it: out/studio.png"
