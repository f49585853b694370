#!/usr/bin/env bash
# Renders the studio at each workflow step (under Xvfb when there is no display) and writes the
# pictures the user guide shows to docs/images/. Run after a build: scripts/make-screenshots.sh
set -euo pipefail
cd "$(dirname "$0")/.."
mkdir -p docs/images
run() {
  local name=$1; shift
  if [ -n "${DISPLAY:-}" ]; then
    ./build/facecap --screenshot "docs/images/$name.png" --size 1600x1000 "$@"
  else
    xvfb-run -a -s "-screen 0 1920x1080x24" ./build/facecap --screenshot "docs/images/$name.png" --size 1600x1000 "$@"
  fi
}
# Each step with what makes it meaningful (options the studio understands; see facecap --help).
run 1-capture --step Capture --source synth --seconds 3 --frames 10
run 2-calibrate --step Calibrate --source synth-target --calibrate-demo --seconds 20 --frames 10
run 3-track --step Track --source synth --seconds 7 --frames 20
run 4-face --step Face --expression joy
run 5-map --step Map --markers synth
run 6-perform --step Perform --markers synth --perform-frame 18
export_dir="${TMPDIR:-/tmp}/facecap-export"
mkdir -p "$export_dir"
run 7-export --step Export --markers synth --export "$export_dir"
