#!/usr/bin/env bash
# Memory and time of long takes (issue 15): `facecap perform` on marker files of 1, 5 and 10
# minutes at 30 fps (1800, 9000, 18000 frames), and `facecap track` on stereo takes of the same
# lengths. The takes repeat a short rendered performance (the demo's markers, a synthetic take's
# images as symbolic links), so only facecap's own memory grows with the length.
# Usage: scripts/bench_long_takes.sh [BUILD_DIR] [MINUTES...]   (default: build 1 5 10)
# LONG_TAKES=perform|track runs one command only (default both).
# Prints one markdown row per run: command, minutes, frames, wall and CPU s, peak RSS MB, both per
# 1000 frames, and the load average when the run ended. REPEAT=N runs each N times.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD="${1:-build}"
shift || true
MINUTES=(1 5 10)
if [ $# -gt 0 ]; then MINUTES=("$@"); fi
EXE="$BUILD/facecap"
WORK="${TMPDIR:-/tmp}/facecap_long_takes_${LONG_TAKES:-both}"
rm -rf "$WORK" && mkdir -p "$WORK"

# A short performance: the demo's tracked markers (96 frames) and a 60-frame synthetic take.
"$EXE" demo --out "$WORK/demo" --frames 96 > /dev/null
"$EXE" synth --out "$WORK/take" --frames 60 > /dev/null
python3 - "$WORK" <<'PY'
import json, sys
work = sys.argv[1]
rig = json.load(open(f"{work}/take/take.json"))["rig"]
def cam(c):
    k = [c["fx_px"], 0, c["cx_px"], 0, c["fy_px"], c["cy_px"], 0, 0, 1]
    return k, c["dist"]
kl, dl = cam(rig["left"]); kr, dr = cam(rig["right"])
R = rig["right_from_left"]["R"]; T = rig["right_from_left"]["t_mm"]
def mat(name, rows, cols, data):
    return (f"{name}: !!opencv-matrix\n   rows: {rows}\n   cols: {cols}\n   dt: d\n   data: [ "
            + ", ".join(repr(float(x)) for x in data) + " ]\n")
with open(f"{work}/rig.yml", "w") as f:
    f.write("%YAML:1.0\n---\nfacecap_rig_version: 1\nmethod: truth\n")
    f.write(f"image_width: {rig['left']['width_px']}\nimage_height: {rig['left']['height_px']}\n")
    f.write(mat("K1", 3, 3, kl) + mat("D1", 1, 5, dl) + mat("K2", 3, 3, kr) + mat("D2", 1, 5, dr))
    f.write(mat("R", 3, 3, R) + mat("T", 3, 1, T))
PY

# The demo's marker rows repeated with frame numbers and times running on.
make_markers() {  # frames out
  python3 - "$WORK/demo/markers.csv" "$1" "$2" <<'PY'
import sys
src, frames, out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
lines = open(src).read().splitlines()
header, rows = lines[0], [l.split(",") for l in lines[1:] if l]
by_frame = {}
for r in rows: by_frame.setdefault(int(r[0]), []).append(r)
keys = sorted(by_frame)
with open(out, "w") as f:
    f.write(header + "\n")
    for i in range(frames):
        for r in by_frame[keys[i % len(keys)]]:
            f.write(",".join([str(i), "%.6f" % (i / 30.0)] + r[2:]) + "\n")
PY
}

# Each run REPEAT times (default 1); a row per run. CPU = user + system seconds of the process: on
# a shared machine it is the length-linearity measure (wall time also counts other processes).
measure() {  # label minutes frames command...
  local label=$1 minutes=$2 frames=$3
  shift 3
  for ((r = 0; r < ${REPEAT:-1}; r++)); do
    /usr/bin/time -f "%e %U %S %M" -o "$WORK/time.txt" "$@" > "$WORK/out.txt" 2>&1 || { cat "$WORK/out.txt"; exit 1; }
    read -r wall user sys kb < "$WORK/time.txt"
    awk -v l="$label" -v m="$minutes" -v f="$frames" -v w="$wall" -v u="$user" -v s="$sys" -v k="$kb" \
      -v load="$(cut -d' ' -f1 /proc/loadavg)" 'BEGIN { printf "| %s | %d | %d | %.1f | %.1f | %.0f | %.2f | %.2f | %s |\n",
        l, m, f, w, u + s, k / 1024, 1000 * w / f, 1000 * (u + s) / f, load }'
  done
}

echo "| command | minutes | frames | wall s | CPU s | peak RSS MB | wall s per 1000 frames | CPU s per 1000 frames | load |"
echo "|---|---|---|---|---|---|---|---|---|"
WHAT="${LONG_TAKES:-both}"
for m in "${MINUTES[@]}"; do
  [ "$WHAT" = track ] && break
  frames=$((m * 1800))
  make_markers "$frames" "$WORK/markers_$m.csv"
  measure "perform (default keys)" "$m" "$frames" "$EXE" perform --markers "$WORK/markers_$m.csv" \
    --out "$WORK/anim_$m.glb"
  rm -f "$WORK/anim_$m.glb"
done
for m in "${MINUTES[@]}"; do
  [ "$WHAT" = perform ] && break
  frames=$((m * 1800))
  rm -rf "$WORK/long_$m" && mkdir -p "$WORK/long_$m/left" "$WORK/long_$m/right"
  for ((i = 0; i < frames; i++)); do
    src=$(printf "%06d.png" $((i % 60)))
    dst=$(printf "%06d.png" "$i")
    ln -s "$WORK/take/left/$src" "$WORK/long_$m/left/$dst"
    ln -s "$WORK/take/right/$src" "$WORK/long_$m/right/$dst"
  done
  measure "track (CSV + C3D + TRC)" "$m" "$frames" "$EXE" track --rig "$WORK/rig.yml" \
    --left "$WORK/long_$m/left/*.png" --right "$WORK/long_$m/right/*.png" --out "$WORK/m_$m.csv" \
    --c3d "$WORK/m_$m.c3d" --trc "$WORK/m_$m.trc" --quiet
  rm -rf "$WORK/long_$m"
done
