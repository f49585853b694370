#!/usr/bin/env bash
# Runs every Google Benchmark program in build/ (5 repetitions, medians) and writes the tables of
# docs/benchmarks.md. The machines are shared and noisy: compare medians and ratios, not single runs.
# Usage: scripts/run-benchmarks.sh [--quick]   (--quick: 3 repetitions, shorter minimum time)
set -euo pipefail
cd "$(dirname "$0")/.."
reps=5; min_time=0.5
if [ "${1:-}" = "--quick" ]; then reps=3; min_time=0.2; fi
out=build/bench-results
mkdir -p "$out"
for bench in build/*_bench; do
  name=$(basename "$bench")
  echo "running $name" >&2
  # One core, as the goals are stated per core.
  taskset -c 0 "$bench" --benchmark_repetitions=$reps --benchmark_min_time=$min_time \
    --benchmark_report_aggregates_only=true --benchmark_format=json > "$out/$name.json"
done
python3 scripts/benchmarks_to_markdown.py "$out" > docs/benchmarks.md
echo "wrote docs/benchmarks.md" >&2
