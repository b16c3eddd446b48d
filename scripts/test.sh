#!/usr/bin/env bash
# What CI runs: the packages, then the whole test suite through ctest against both LibTorch versions (Debian's
# 1.13, and pip's 2.11 with the CUDA kernels compiled and linked in; without a GPU the [cuda] tests report
# skipped), then the operator tests again under AddressSanitizer + UBSan (Debian's LibTorch). Prints the time
# of each stage. Exits non-zero on any failure.
#
#   scripts/test.sh [--torch debian|pip|both] [BUILD_DIR]
#     --torch   which LibTorch builds are tested (default both; the sanitizer pass runs with debian and both)
#     BUILD_DIR default build; pip's build goes to BUILD_DIR-torch2, the sanitizer build to BUILD_DIR-sanitize
set -euo pipefail
cd "$(dirname "$0")/.."
torch=both
if [ "${1:-}" = "--torch" ]; then
  torch=${2:-}
  shift 2 || true
fi
case $torch in
  debian | pip | both) ;;
  *) echo "test.sh: --torch: expected debian, pip or both, got '$torch'" >&2; exit 2 ;;
esac
build=${1:-build}
jobs=$(nproc)

start=$(date +%s)
last=$start
times=()
lap() {  # lap NAME: the time since the previous lap
  local now
  now=$(date +%s)
  times+=("$1 $((now - last)) s")
  echo "test.sh: $1 done in $((now - last)) s"
  last=$now
}

configure() {  # configure DIR BUILD_TYPE [CMAKE ARGS...]: Ninja for new build directories
  local dir=$1 type=$2
  shift 2
  local generator=()
  [ -f "$dir/CMakeCache.txt" ] || ! command -v ninja >/dev/null || generator=(-G Ninja)
  cmake -S . -B "$dir" "${generator[@]}" -DCMAKE_BUILD_TYPE="$type" "$@"
}

# ctest runs $jobs test processes at once, each with 2 OpenMP threads: with libgomp's default spin-waiting
# they starve each other (5-7x slower steps measured on 2 busy cores), so waiting threads sleep.
export OMP_WAIT_POLICY=passive
suite() {  # suite DIR: the whole ctest suite
  ctest --test-dir "$1" --output-on-failure -j "$jobs" --timeout 900
}

bash scripts/setup.sh
lap "setup (Debian packages)"
if [ "$torch" != debian ]; then
  prefix=$(bash scripts/setup.sh --torch pip)
  lap "setup (pip's torch)"
fi

if [ "$torch" != pip ]; then
  configure "$build" Release
  cmake --build "$build" -j "$jobs"
  lap "build, LibTorch 1.13"
  suite "$build"
  lap "tests, LibTorch 1.13"
fi

if [ "$torch" != debian ]; then
  configure "$build-torch2" Release -DCMAKE_PREFIX_PATH="$prefix" -DDMCF_WITH_CUDA=ON
  cmake --build "$build-torch2" -j "$jobs"
  lap "build, LibTorch 2.11 + CUDA kernels"
  suite "$build-torch2"
  lap "tests, LibTorch 2.11"
fi

if [ "$torch" != pip ]; then
  # The operator and module tests under the sanitizers; the Python check loads an uninstrumented interpreter,
  # so it stays out.
  configure "$build-sanitize" Sanitize
  cmake --build "$build-sanitize" -j "$jobs" --target test_ops test_modules
  UBSAN_OPTIONS=print_stacktrace=1 \
    ctest --test-dir "$build-sanitize" --output-on-failure -j "$jobs" --timeout 1800 -L ops -LE python
  lap "sanitizer build and tests"
fi

echo "test.sh: all passed in $(($(date +%s) - start)) s:"
printf '  %s\n' "${times[@]}"
