#!/usr/bin/env bash
# What CI runs: system packages, configure, build, the whole test suite through ctest, then the operator
# tests again under AddressSanitizer + UBSan in a second build.
# Usage: scripts/test.sh [build-dir]   (default: build; the sanitizer build goes to <build-dir>-sanitize).
# Exits non-zero on any failure.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
jobs=$(nproc)

bash scripts/setup.sh

configure() {  # configure DIR BUILD_TYPE: Ninja for new build directories, else what the directory has
  local generator=()
  [ -f "$1/CMakeCache.txt" ] || ! command -v ninja >/dev/null || generator=(-G Ninja)
  cmake -S . -B "$1" "${generator[@]}" -DCMAKE_BUILD_TYPE="$2"
}

configure "$build" Release
cmake --build "$build" -j "$jobs"
# ctest runs $jobs test processes at once, each with 2 OpenMP threads: with libgomp's default spin-waiting
# they starve each other (5-7x slower steps measured on 2 busy cores), so waiting threads sleep.
export OMP_WAIT_POLICY=passive
ctest --test-dir "$build" --output-on-failure -j "$jobs" --timeout 900

# The operator and module tests under the sanitizers; the Python check loads an uninstrumented interpreter,
# so it stays out.
configure "$build-sanitize" Sanitize
cmake --build "$build-sanitize" -j "$jobs" --target test_ops test_modules
UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --test-dir "$build-sanitize" --output-on-failure -j "$jobs" --timeout 1800 -L ops -LE python
