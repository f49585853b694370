#!/usr/bin/env bash
# The hostile-input table of issue 15, end to end with a built facecap: every named example of each
# row (inputs made here, from facecap's own synthetic takes), run as a user would, and judged by
# what a user sees: the exit code, the first error line, the previous output kept (byte for byte),
# no 0-byte or temporary files, and time / peak memory for the rows about them.
# Usage: scripts/hostile_inputs.sh [BUILD_DIR]   (default build; HOSTILE_LONG=0 skips the 9-minute take)
# Prints one markdown row per example: row, example, exit, seconds, peak MB, verdict, message.
set -uo pipefail
cd "$(dirname "$0")/.."
BUILD="${1:-build}"
EXE="$(pwd)/$BUILD/facecap"
W="${TMPDIR:-/tmp}/facecap_hostile"
rm -rf "$W" && mkdir -p "$W"
export MESA_SHADER_CACHE_DISABLE=true

# run NAME LIMIT_KB ARGS...: runs facecap with `ulimit -f LIMIT_KB` (0 = none); sets EXIT, SECS, MB, MSG.
run() {
  local name=$1 limit=$2
  shift 2
  (
    [ "$limit" -gt 0 ] && ulimit -f "$limit"
    exec /usr/bin/time -f "%e %M" -o "$W/$name.time" "$EXE" "$@"
  ) > "$W/$name.log" 2>&1
  EXIT=$?
  read -r SECS KB < <(tail -1 "$W/$name.time" 2>/dev/null || echo "0 0")
  MB=$(( ${KB:-0} / 1024 ))
  MSG=$(grep -m1 -i "facecap.*error\|refused\|note:\|warning" "$W/$name.log" | cut -c1-150 | tr '|' '/')
  [ -z "$MSG" ] && MSG=$(tail -1 "$W/$name.log" | cut -c1-150 | tr '|' '/')
}
row() { echo "| $1 | $2 | $EXIT | $SECS | $MB | $3 | ${MSG} |"; }
# error_row ROW EXAMPLE PATTERN [KEPT_FILE KEPT_BYTES_FILE]: a clear error is a non-zero exit whose
# message matches PATTERN (and, when given, the previous output kept byte for byte).
error_row() {
  local verdict="clear error"
  [ "$EXIT" -eq 0 ] && verdict="NOT REFUSED (exit 0)"
  grep -qiE -e "$3" "$W/$4.log" || verdict="$verdict, VAGUE (no '$3')"
  if [ $# -ge 6 ]; then cmp -s "$5" "$6" || verdict="$verdict, PREVIOUS OUTPUT LOST"; fi
  if find "$W" -name '*.facecap-partial-*' | grep -q .; then verdict="$verdict, TEMPORARY LEFT"; fi
  row "$1" "$2" "$verdict"
}

echo "| row | example | exit | s | peak MB | verdict | message |"
echo "|---|---|---|---|---|---|---|"

# Inputs: a 24-frame synthetic take with calibration views, its true rig, the demo's markers.
"$EXE" synth --out "$W/take" --frames 24 --calib-views 8 > "$W/synth.log" 2>&1 || { cat "$W/synth.log"; exit 1; }
"$EXE" demo --out "$W/demo" --frames 48 > "$W/demo.log" 2>&1 || { cat "$W/demo.log"; exit 1; }
python3 - "$W" <<'PY'
import json, sys
work = sys.argv[1]
rig = json.load(open(f"{work}/take/take.json"))["rig"]
def cam(c):
    return [c["fx_px"], 0, c["cx_px"], 0, c["fy_px"], c["cy_px"], 0, 0, 1], c["dist"]
def mat(name, rows, cols, data):
    return (f"{name}: !!opencv-matrix\n   rows: {rows}\n   cols: {cols}\n   dt: d\n   data: [ "
            + ", ".join(repr(float(x)) for x in data) + " ]\n")
def write(path, R, T):
    kl, dl = cam(rig["left"]); kr, dr = cam(rig["right"])
    with open(path, "w") as f:
        f.write("%YAML:1.0\n---\nfacecap_rig_version: 1\nmethod: truth\n")
        f.write(f"image_width: {rig['left']['width_px']}\nimage_height: {rig['left']['height_px']}\n")
        f.write(mat("K1", 3, 3, kl) + mat("D1", 1, 5, dl) + mat("K2", 3, 3, kr) + mat("D2", 1, 5, dr))
        f.write(mat("R", 3, 3, R) + mat("T", 3, 1, T))
R = rig["right_from_left"]["R"]; T = rig["right_from_left"]["t_mm"]
write(f"{work}/rig.yml", R, T)
write(f"{work}/zero.yml", [1, 0, 0, 0, 1, 0, 0, 0, 1], [0, 0, 0])
write(f"{work}/swapped.yml", R, [-t for t in T])
PY
L="$W/take/left/*.png"
R="$W/take/right/*.png"
TRACK=(track --rig "$W/rig.yml" --left "$L" --right "$R" --quiet)
CAL="$W/take/calibration"
CALARGS=(calibrate --method zhang --pattern chessboard:9x6:25)

# --- out of memory ---------------------------------------------------------------------------------
if [ "${HOSTILE_LONG:-1}" != 0 ]; then
  python3 - "$W/demo/markers.csv" 16667 "$W/long.csv" <<'PY'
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
  run long 0 perform --markers "$W/long.csv" --out "$W/long.glb"
  v="ok (exit 0, ${MB} MB)"; [ "$EXIT" -ne 0 ] && v="FAILED"; [ "$MB" -gt 1024 ] && v="$v, OVER 1 GB"
  row "out of memory" "perform --markers, 16,667 frames" "$v"
  run long50 0 perform --markers "$W/long.csv" --out "$W/long50.glb" --max-keyframes 50
  v="ok (exit 0, ${MB} MB)"; [ "$EXIT" -ne 0 ] && v="FAILED"; [ "$MB" -gt 1024 ] && v="$v, OVER 1 GB"
  row "out of memory" "... --max-keyframes 50" "$v"
  rm -f "$W"/long*.glb
fi

# --- hang with runaway memory ------------------------------------------------------------------------
python3 - "$W/wrap.ply" <<'PY'
import os, sys
head = (b"ply\nformat binary_little_endian 1.0\nelement vertex 1537228672809129302\n"
        b"property float x\nproperty float y\nproperty float z\nelement face 1\n"
        b"property list uchar int vertex_indices\nend_header\n")
open(sys.argv[1], "wb").write(head + os.urandom(92 * 1024 - len(head)))
PY
run ply 0 face --mesh "$W/wrap.ply" --out "$W/ply.obj"
error_row "hang" "binary PLY, element vertex 1537228672809129302" "wrap.ply" ply
python3 - "$W" <<'PY'
import random, sys
random.seed(3)
for side in ("l", "r"):
    with open(f"{sys.argv[1]}/big_{side}.pgm", "wb") as f:
        f.write(b"P5\n8000 8000\n255\n")
        row = bytes(random.randrange(256) for _ in range(8000))
        for y in range(8000): f.write(row[y % 97:] + row[:y % 97])
PY
run big 0 "${CALARGS[@]}" --left "$W/big_l.pgm" --right "$W/big_r.pgm" --out "$W/big.yml"
error_row "hang" "8000x8000 pair, no target (${SECS} s)" "big_l.pgm|no .*(board|target)" big
rm -f "$W"/big_*.pgm

# --- success reported, data lost (full disk: ulimit -f) -------------------------------------------------
echo previous > "$W/rig_prev.yml"; cp "$W/rig_prev.yml" "$W/full_rig.yml"
run fullcal 1 "${CALARGS[@]}" --left "$CAL/left/*.png" --right "$CAL/right/*.png" --out "$W/full_rig.yml"
error_row "data lost" "full disk: calibrate --out rig.yml" "write failed" fullcal "$W/full_rig.yml" "$W/rig_prev.yml"
run trcok 0 "${TRACK[@]}" --out "$W/t.csv" --trc "$W/t.trc"
cp "$W/t.trc" "$W/t_prev.trc"
run fulltrc $(( $(stat -c %s "$W/t.csv") / 1024 + 1 )) "${TRACK[@]}" --out "$W/t2.csv" --trc "$W/t.trc"
error_row "data lost" "full disk: track --trc" "t.trc: write failed" fulltrc "$W/t.trc" "$W/t_prev.trc"

# --- a good output destroyed by a failed run -----------------------------------------------------------
run good 0 "${TRACK[@]}" --out "$W/m.csv" --c3d "$W/m.c3d" --trc "$W/m.trc"
for f in m.csv m.c3d m.trc; do cp "$W/$f" "$W/prev_$f"; done
mkdir -p "$W/cut/left" "$W/cut/right"
cp "$W"/take/left/*.png "$W/cut/left/"; cp "$W"/take/right/*.png "$W/cut/right/"
f10=$(ls "$W"/cut/left/*.png | sed -n 11p); head -c 2000 "$f10" > "$f10.cut" && mv "$f10.cut" "$f10"
run cut 0 track --rig "$W/rig.yml" --left "$W/cut/left/*.png" --right "$W/cut/right/*.png" --quiet \
  --out "$W/m.csv" --c3d "$W/m.c3d" --trc "$W/m.trc"
error_row "output destroyed" "truncated PNG at frame 10: marker CSV" "$(basename "$f10")" cut "$W/m.csv" "$W/prev_m.csv"
error_row "output destroyed" "... C3D" "$(basename "$f10")" cut "$W/m.c3d" "$W/prev_m.c3d"
error_row "output destroyed" "... TRC" "$(basename "$f10")" cut "$W/m.trc" "$W/prev_m.trc"
cp "$W/demo/markers.csv" "$W/prev_demo.csv"
run demofull 16 demo --out "$W/demo" --frames 48
error_row "output destroyed" "full disk: demo/markers.csv" "write failed" demofull "$W/demo/markers.csv" "$W/prev_demo.csv"
run preset 0 colour-preset --colour blue --out "$W/blue.json"; cp "$W/blue.json" "$W/prev_blue.json"
run presetfull 1 colour-preset --colour blue --out "$W/blue.json"
error_row "output destroyed" "full disk: colour-preset" "write failed" presetfull "$W/blue.json" "$W/prev_blue.json"
run target 0 make-target --pattern circles30 --out "$W/t.png" --dpi 100; cp "$W/t.png" "$W/prev_t.png"
run targetfull 1 make-target --pattern circles30 --out "$W/t.png" --dpi 100
error_row "output destroyed" "full disk: make-target" "write failed" targetfull "$W/t.png" "$W/prev_t.png"
run mf 0 make-face --out "$W/f.obj" --markers "$W/l.json"; cp "$W/l.json" "$W/prev_l.json"
run mffull 64 make-face --out "$W/f.obj" --markers "$W/l.json"
error_row "output destroyed" "full disk: make-face --markers" "write failed" mffull "$W/l.json" "$W/prev_l.json"

# --- silently wrong -------------------------------------------------------------------------------------
mkdir -p "$W/four/l" "$W/four/r" "$W/three/l" "$W/three/r"
first_l=$(ls "$CAL"/left/*.png | head -1); first_r=$(ls "$CAL"/right/*.png | head -1)
for i in 0 1 2 3; do cp "$first_l" "$W/four/l/$i.png"; cp "$first_r" "$W/four/r/$i.png"; done
echo previous > "$W/cal.yml"; cp "$W/cal.yml" "$W/prev_cal.yml"
run four 0 "${CALARGS[@]}" --left "$W/four/l/*.png" --right "$W/four/r/*.png" --out "$W/cal.yml"
error_row "silently wrong" "four copies of one view" "same target pose|different poses" four "$W/cal.yml" "$W/prev_cal.yml"
for i in 0 1 2; do cp "$first_l" "$W/three/l/$i.png"; cp "$first_l" "$W/three/r/$i.png"; done
run three 0 "${CALARGS[@]}" --left "$W/three/l/*.png" --right "$W/three/r/*.png" --out "$W/cal.yml"
error_row "silently wrong" "three identical images (left = right)" "same|identical|baseline|pose" three "$W/cal.yml" "$W/prev_cal.yml"
"$EXE" demo --out "$W/demo2" --frames 8 > /dev/null 2>&1
python3 - "$W/demo2/setup.json" "$W/bigvertex.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
def patch(o):
    if isinstance(o, dict):
        for k, v in o.items():
            if k == "vertex" and isinstance(v, int): o[k] = 1099511627776; return True
            if patch(v): return True
    if isinstance(o, list):
        for v in o:
            if patch(v): return True
    return False
patch(s); json.dump(s, open(sys.argv[2], "w"))
PY
run setup 0 perform --markers "$W/demo/markers.csv" --setup "$W/bigvertex.json" --out "$W/sv.glb"
error_row "silently wrong" "setup vertex 1099511627776" "vertex|1099511627776" setup
python3 - "$W/range.obj" <<'PY'
import sys
lines = ["v 0 0 0", "v 100 0 0", "v 100 100 0", "v 0 100 0", "f 1 2 3"] + [f"f 1 2 {10 + i}" for i in range(347)]
open(sys.argv[1], "w").write("\n".join(lines) + "\n")
PY
run range 0 face --mesh "$W/range.obj" --out "$W/range_out.obj"
error_row "silently wrong" "347 out-of-range OBJ faces" "347 faces" range
python3 - "$W/demo/markers.csv" "$W" <<'PY'
import sys
lines = open(sys.argv[1]).read().splitlines()
h = lines[0].split(",")
x = h.index("x_mm") if "x_mm" in h else 3
nan = list(lines); r = nan[20].split(","); r[x] = "nan"; nan[20] = ",".join(r)
open(f"{sys.argv[2]}/nan.csv", "w").write("\n".join(nan) + "\n")
dup = list(lines); r = dup[20].split(","); r[x] = str(float(r[x]) + 1.0); dup.insert(21, ",".join(r))
open(f"{sys.argv[2]}/dup.csv", "w").write("\n".join(dup) + "\n")
big = list(lines); r = big[20].split(","); r[0] = "1e30"; big[20] = ",".join(r)
open(f"{sys.argv[2]}/frame1e30.csv", "w").write("\n".join(big) + "\n")
PY
run nan 0 perform --markers "$W/nan.csv" --out "$W/nan.glb"
error_row "silently wrong" "one NaN in a marker CSV" "line 21" nan
run dup 0 perform --markers "$W/dup.csv" --out "$W/dup.glb"
error_row "silently wrong" "conflicting duplicate row" "line 22" dup
mkdir -p "$W/lr/left" "$W/lr/right"
"$EXE" synth --out "$W/take20" --frames 20 > /dev/null 2>&1
cp "$W"/take20/left/*.png "$W/lr/left/"; ls "$W"/take20/right/*.png | head -15 | xargs -I{} cp {} "$W/lr/right/"
run lr 0 track --rig "$W/rig.yml" --left "$W/lr/left/*.png" --right "$W/lr/right/*.png" --out "$W/lr.csv" --quiet
error_row "silently wrong" "20 left vs 15 right frames" "20 images|15 images" lr
run frames 0 synth --frames 4294967297 --out "$W/huge_take"
error_row "silently wrong" "synth --frames 4294967297" "--frames must be" frames
echo previous > "$W/phys.obj"; cp "$W/phys.obj" "$W/prev_phys.obj"
run phys 0 face --mode physical --frames -5 --out "$W/phys.obj"
error_row "silently wrong" "face --mode physical --frames -5" "--frames must be" phys "$W/phys.obj" "$W/prev_phys.obj"
python3 - "$(pwd)/assets/faces/default_face.obj" "$W/moved_cm.obj" <<'PY'
import sys
out = []
for l in open(sys.argv[1]):
    if l.startswith("v "):
        x, y, z = map(float, l.split()[1:4]); out.append("v %.6f %.6f %.6f\n" % ((x + 500) / 10, y / 10, z / 10))
    else: out.append(l)
open(sys.argv[2], "w").writelines(out)
PY
run moved 0 face --mesh "$W/moved_cm.obj" --expression joy --out "$W/moved_joy.obj"
v="ok: rig carried, written in cm"; [ "$EXIT" -ne 0 ] && v="FAILED"
grep -q "in cm as the input" "$W/moved.log" || v="$v, UNITS NOT SAID"
MSG=$(grep -m1 "cm" "$W/moved.log" | cut -c1-150); row "silently wrong" "face --mesh 500 mm off, in cm" "$v"

# --- vague ----------------------------------------------------------------------------------------------
run zero 0 track --rig "$W/zero.yml" --left "$L" --right "$R" --out "$W/z.csv" --quiet
error_row "vague" "rig with zero baseline" "baseline is 0" zero
run swapped 0 track --rig "$W/swapped.yml" --left "$L" --right "$R" --out "$W/s.csv" --quiet
error_row "vague" "swapped cameras" "swapped" swapped
mkdir -p "$W/nomark/left" "$W/nomark/right"
cp "$CAL"/left/*.png "$W/nomark/left/"; cp "$CAL"/right/*.png "$W/nomark/right/"
run nomark 0 track --rig "$W/rig.yml" --left "$W/nomark/left/*.png" --right "$W/nomark/right/*.png" --out "$W/n.csv" --quiet
error_row "vague" "no markers visible" "never initialised|no markers|markers" nomark
printf 'P5\n1 1\n255\n\0' > "$W/tiny_l.pgm"; cp "$W/tiny_l.pgm" "$W/tiny_r.pgm"
run tiny 0 "${CALARGS[@]}" --left "$W/tiny_l.pgm" --right "$W/tiny_r.pgm" --out "$W/tiny.yml"
error_row "vague" "1x1 image" "1x1 px" tiny
if grep -q Assertion "$W/tiny.log"; then echo "| vague | 1x1 image | | | | RAW OPENCV TEXT | |"; fi
(ulimit -v 400000; exec "$EXE" perform --markers "$W/demo/markers.csv" --out "$W/oom.glb") > "$W/oom.log" 2>&1
EXIT=$?; SECS=-; MB=-; MSG=$(grep -m1 -i error "$W/oom.log" | cut -c1-150)
error_row "vague" "allocator failure (ulimit -v 400 MB)" "out of memory|cannot|error" oom
run f1e30 0 perform --markers "$W/frame1e30.csv" --out "$W/f.glb"
error_row "vague" "a frame of 1e30 in a marker CSV" "line 21" f1e30
