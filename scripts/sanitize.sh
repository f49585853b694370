#!/usr/bin/env bash
# The sanitized half of the test command (issue 15): an AddressSanitizer + UndefinedBehaviorSanitizer
# build (clang, its own folder, -j2) of the loader and file-writing unit tests, and a bounded
# libFuzzer run of every loader in fuzz/ (FACECAP_FUZZ_SECONDS each, default 5). Any sanitizer
# report, crash, leak or uncaught non-facecap exception fails. Prints the time it added.
# Usage: scripts/sanitize.sh [extra ctest arguments]   (FACECAP_SAN_BUILD=DIR to change the folder)
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD="${FACECAP_SAN_BUILD:-build-san}"
SECONDS_EACH="${FACECAP_FUZZ_SECONDS:-5}"
start=$(date +%s)
# The unit tests that exercise every loader and writer (the modules' parsing code).
TESTS=(core/file_io core/mesh_io core/json_file core/planar_target io/marker_csv_reader io/marker_files
       perform/input_validation perform/setup_file perform/correspondences calib/rig_file
       calib/rig_yaml_subset tracking/colour_predicate capture/marker_layout)
targets=()
for t in "${TESTS[@]}"; do targets+=("test_${t//\//_}"); done
for f in fuzz/*_fuzz.cc; do n=$(basename "$f" _fuzz.cc); targets+=("fuzz_$n"); done

# No precompiled headers here: a fresh sanitized build took 482 s with them against 443 s without
# (instrumented code generation, not parsing, is its cost; docs/benchmarks.md, session 5).
CC=clang CXX=clang++ cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O0 -g1" \
  -DFACECAP_PRECOMPILE_HEADERS=OFF \
  -DFACECAP_SANITIZE=ON -DFACECAP_BUILD_FUZZ=ON -DFACECAP_FUZZ_SECONDS="$SECONDS_EACH" \
  -DFACECAP_BUILD_STUDIO=OFF -DFACECAP_BUILD_BENCH=OFF -DFACECAP_BUILD_TESTS=ON > "$BUILD.configure.log"
cmake --build "$BUILD" -j2 --target "${targets[@]}"
built=$(date +%s)

regex="^($(IFS='|'; echo "${TESTS[*]}")|fuzz/.*)\$"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:strict_string_checks=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
ctest --test-dir "$BUILD" -R "$regex" --output-on-failure -j2 "$@"
end=$(date +%s)
echo "sanitize.sh: sanitized build $((built - start)) s, sanitized tests and fuzzing $((end - built)) s"
