#!/usr/bin/env bash
# The layout test: every C++ source of the project (src, include, tests, bench, fuzz) is as
# clang-format lays it out with the repository's .clang-format. Lists the files that are not and
# exits 1; exits 77 (ctest's "skipped") where clang-format is not installed.
# Fix with: scripts/check-format.sh --fix
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v clang-format >/dev/null 2>&1; then
  echo "check-format.sh: clang-format is not installed (Debian package clang-format); skipped"
  exit 77
fi
mapfile -t files < <(find src include tests bench fuzz -name '*.cc' -o -name '*.h' | sort)
if [ "${1:-}" = "--fix" ]; then
  clang-format -i "${files[@]}"
  exit 0
fi
# One clang-format run over every file; its "code should be clang-formatted" reports name them.
mapfile -t bad < <(clang-format --dry-run -Werror "${files[@]}" 2>&1 | grep -o '^[^:]*:[0-9]*:[0-9]*: error' |
  cut -d: -f1 | sort -u || true)
if [ ${#bad[@]} -ne 0 ]; then
  echo "check-format.sh: ${#bad[@]} file(s) differ from .clang-format's layout (fix: scripts/check-format.sh --fix):"
  printf '  %s\n' "${bad[@]}"
  exit 1
fi
echo "check-format.sh: ${#files[@]} files laid out as .clang-format says"
