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


def main(folder):
    files = sorted(pathlib.Path(folder).glob("*.json"))
    print("# Benchmarks\n")
    print("Measured by `scripts/run-benchmarks.sh`: every program in `bench/`, pinned to one core, "
          "5 repetitions, medians (and the spread as the coefficient of variation). The machines "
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
