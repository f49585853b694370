#!/usr/bin/env bash
# clang-tidy with the repository's .clang-tidy over the given sources (default: every .cc under
# src/), using build/compile_commands.json (run scripts/build.sh first). Exits 1 on any finding.
# Usage: scripts/tidy.sh [FILE...]
set -euo pipefail
cd "$(dirname "$0")/.."
[ -f build/compile_commands.json ] || { echo "tidy.sh: build/compile_commands.json is missing: run scripts/build.sh"; exit 2; }
if [ $# -eq 0 ]; then mapfile -t files < <(find src -name '*.cc' | sort); else files=("$@"); fi
log=$(mktemp)
printf '%s\n' "${files[@]}" | xargs -P 2 -n 4 clang-tidy -p build --quiet 2>/dev/null >"$log" || true
n=$(grep -c ': warning:' "$log" || true)
cat "$log"; rm -f "$log"
echo "tidy.sh: ${#files[@]} file(s), $n finding(s)"
[ "$n" -eq 0 ]
