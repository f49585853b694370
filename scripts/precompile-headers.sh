#!/usr/bin/env bash
# Prints ON or OFF: whether a build should precompile the third-party headers
# (FACECAP_PRECOMPILE_HEADERS). ON on a fresh machine, whose compiler cache is empty: it cuts a
# third of the compile time. OFF once ccache holds a build: ccache serves every source from any
# checkout then, which it cannot do for sources compiled against a precompiled header.
# The environment variable FACECAP_PRECOMPILE_HEADERS=ON|OFF overrides the choice.
set -euo pipefail
if [ -n "${FACECAP_PRECOMPILE_HEADERS:-}" ]; then
  echo "$FACECAP_PRECOMPILE_HEADERS"
  exit 0
fi
files=$(ccache --print-stats 2>/dev/null | awk '$1 == "files_in_cache" { print $2 }' || true)
if [ "${files:-0}" -lt 500 ]; then echo ON; else echo OFF; fi
