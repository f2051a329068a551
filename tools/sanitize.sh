#!/usr/bin/env bash
# The sanitizer stage: builds the program and the unit tests with AddressSanitizer and
# UndefinedBehaviorSanitizer (-DSPAMGUV_SANITIZE=ON, Debug) and runs the `unit` label: the
# GoogleTest units and the bad-input cases. Leaks count as failures; only the system libraries'
# own start-up allocations are suppressed (tests/sanitizer/lsan.supp).
# Usage: tools/sanitize.sh [build-dir]   (default: build-asan; run tools/setup.sh once before)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$here/build-asan}"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
start=$SECONDS
cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=Debug -DSPAMGUV_SANITIZE=ON
# the unit label needs only these two targets (the bad-input cases run the program)
cmake --build "$build" -j 2 --target unit_tests spamguv
built=$SECONDS
ctest --test-dir "$build" -L unit --output-on-failure -j 2
echo "sanitize: build $((built - start)) s, unit tests $((SECONDS - built)) s"
