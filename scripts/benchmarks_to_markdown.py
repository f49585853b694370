#!/usr/bin/env python3
"""Turns Google Benchmark JSON files (one per program) into the tables of docs/benchmarks.md."""
import json
import pathlib
import sys

UNIT = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}  # to milliseconds


def fmt_ms(value_ms):
    if value_ms < 0.01:
        return f"{value_ms * 1000:.2f} µs"
    if value_ms < 100:
        return f"{value_ms:.3g} ms"
    return f"{value_ms:.0f} ms"


# The issues' speed goals: (program, case, goal in ms, what it is).
GOALS = [
    ("face_bench", "BM_GeometricFrame", 0.2, "geometric deformation of the default face, one frame"),
    ("face_bench", "BM_TissueFrame60Hz", 8.0, "one 60 Hz frame of the layered tissue (DOFs changing every frame)"),
    ("face_bench", "BM_TissueSettleFrame60Hz/iterations:100", 8.0, "one held 60 Hz tissue frame during the static settle"),
    ("tracking_bench", "BM_DetectFullStereo/2", 1.0, "full-image detection, 640x480 stereo pair"),
    ("tracking_bench", "BM_DetectRegionsStereo", 0.2, "region-only detection (template initialised)"),
    ("perform_bench", "BM_PipelineFromStereoPair/min_time:2.000", 2.0,
     "whole per-frame pipeline, decoded stereo pair to deformed mesh"),
]
RATIOS = [
    ("tracking_bench", "BM_SimpleBlobDetectorFullStereo", "BM_DetectFullStereo/2", 5.0,
     "full-image detection vs OpenCV's SimpleBlobDetector"),
    ("tracking_bench", "BM_SimpleBlobDetectorRegionsStereo", "BM_DetectRegionsStereo", 5.0,
     "region detection vs SimpleBlobDetector on the same regions"),
    ("perform_bench", "BM_IkFrame/dls:0", "BM_IkFrame/dls:1", None,
     "IK per frame: Jacobian transpose (paper) vs damped least squares"),
]


def median_cpu(rows, name):
    e = rows.get(name, {})
    return e["median"][1] if "median" in e else None


def main(folder):
    files = sorted(pathlib.Path(folder).glob("*.json"))
    tables = {}
    reps = 0
    for f in files:
        data = json.loads(f.read_text())
        rows = {}
        for b in data.get("benchmarks", []):
            if b.get("run_type") != "aggregate":
                continue
            reps = max(reps, int(b.get("repetitions", 0)))
            scale = UNIT.get(b.get("time_unit", "ns"), 1e-6)
            rows.setdefault(b["run_name"], {})[b["aggregate_name"]] = (b["real_time"] * scale, b["cpu_time"] * scale)
        tables[f.stem] = rows
    print("# Benchmarks\n")
    print("## Against the goals\n")
    print("| what | goal | median CPU | met |")
    print("|---|---|---|---|")
    for program, case, goal, what in GOALS:
        value = median_cpu(tables.get(program, {}), case)
        if value is None:
            continue
        print(f"| {what} (`{program}` `{case}`) | ≤ {fmt_ms(goal)} | {fmt_ms(value)} | "
              f"{'yes' if value <= goal else 'no'} |")
    for program, slow, fast, goal, what in RATIOS:
        a, b = median_cpu(tables.get(program, {}), slow), median_cpu(tables.get(program, {}), fast)
        if a is None or not b:
            continue
        met = "" if goal is None else ("yes" if a / b >= goal else "no")
        print(f"| {what} | {'≥ %.0f×' % goal if goal else '—'} | {a / b:.1f}× faster | {met} |")
    print()
    print(f"Measured by `scripts/run-benchmarks.sh`: every program in `bench/`, pinned to one core, "
          f"{reps} repetitions, medians (and the spread as the coefficient of variation). The machines "
          "are shared 2-core VMs: read ratios and orders of magnitude, not the last digit. "
          "Each module's document (`docs/<module>.md`) explains what its cases measure and against "
          "which goal.\n")
    for f in files:
        data = json.loads(f.read_text())
        ctx = data.get("context", {})
        rows = {}
        for b in data.get("benchmarks", []):
            if b.get("run_type") != "aggregate":
                continue
            name = b["run_name"]
            scale = UNIT.get(b.get("time_unit", "ns"), 1e-6)
            entry = rows.setdefault(name, {})
            entry[b["aggregate_name"]] = (b["real_time"] * scale, b["cpu_time"] * scale)
            for key, value in b.items():
                if key in ("items_per_second", "bytes_per_second") and b["aggregate_name"] == "median":
                    entry[key] = value
        print(f"## {f.stem}\n")
        print(f"{ctx.get('num_cpus', '?')} CPUs at {ctx.get('mhz_per_cpu', '?')} MHz, "
              f"load average {', '.join(f'{x:.1f}' for x in ctx.get('load_avg', []))} at the start.\n")
        print("| case | median wall | median CPU | CV (CPU) | rate |")
        print("|---|---|---|---|---|")
        for name, e in rows.items():
            if "median" not in e:
                continue
            wall, cpu = e["median"]
            mean_cpu = e.get("mean", (0, cpu))[1]
            cv = e.get("stddev", (0, 0))[1] / mean_cpu if mean_cpu else 0
            rate = ""
            if "items_per_second" in e:
                rate = f"{e['items_per_second']:.1f} items/s"
            print(f"| `{name}` | {fmt_ms(wall)} | {fmt_ms(cpu)} | {100 * cv:.0f}% | {rate} |")
        print()


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "build/bench-results")
