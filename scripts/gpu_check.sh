#!/usr/bin/env bash
# The GPU check of issue 8, for a machine with an NVIDIA GPU (H100 or H200), PyTorch 2.x with CUDA, nvcc, CMake
# and ninja: configures a fresh build against the Python torch's LibTorch with the CUDA kernels (sm_90), builds
# only the operator library, the CUDA tests and the GPU benchmark, runs the [cuda] tests (skipping counts as a
# failure here) and the benchmark, and prints the figures and the elapsed time. Exits non-zero on any failure.
# Meant to finish within 8 minutes on 16 cores; most of it is the cold build.
#
#   bash scripts/gpu_check.sh [BUILD_DIR]      (default build-gpu; removed first, so the configure is fresh)
#
# Environment: PYTHON (default python3: the interpreter whose torch is used), JOBS (default nproc),
# DMCF_DEPS_PREFIX (a prefix with the build dependencies below: added to the CMake, pkg-config and library
# search paths).
#
# Assumption, not checked on a GPU machine yet: CMake configures the whole tree, so every build dependency of
# scripts/setup.sh except LibTorch must be present (Eigen 3, nanoflann, Catch2 2, yaml-cpp, HDF5, nlohmann-json,
# zstd, zlib, cairo, giflib, fontconfig); only the three targets are built. Where one is missing the configure
# stops with CMake's message naming it; install them, or point DMCF_DEPS_PREFIX at a prefix that has them.
set -euo pipefail
start=$(date +%s)
cd "$(dirname "$0")/.."
build=${1:-build-gpu}
python=${PYTHON:-python3}
jobs=${JOBS:-$(nproc)}

say() { echo "gpu_check: $* ($(($(date +%s) - start)) s)"; }
fail() {
  echo "gpu_check: FAILED: $* ($(($(date +%s) - start)) s)" >&2
  exit 1
}

command -v nvidia-smi >/dev/null && nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader
torch_prefix=$("$python" -c 'import torch; print(torch.utils.cmake_prefix_path)') ||
  fail "$python cannot import torch"
"$python" -c 'import torch, sys
if not torch.cuda.is_available(): sys.exit("torch sees no CUDA device")
print("gpu_check: torch", torch.__version__, "CUDA", torch.version.cuda, "on", torch.cuda.get_device_name(0))' ||
  fail "no CUDA device visible to $python's torch"
command -v nvcc >/dev/null || export PATH="/usr/local/cuda/bin:$PATH"
command -v nvcc >/dev/null || fail "nvcc not found (PATH, /usr/local/cuda/bin)"

prefix="$torch_prefix"
if [ -n "${DMCF_DEPS_PREFIX:-}" ]; then
  prefix="$DMCF_DEPS_PREFIX;$prefix"
  export PKG_CONFIG_PATH="$DMCF_DEPS_PREFIX/lib/pkgconfig:$DMCF_DEPS_PREFIX/lib/x86_64-linux-gnu/pkgconfig:$DMCF_DEPS_PREFIX/share/pkgconfig:${PKG_CONFIG_PATH:-}"
  export LD_LIBRARY_PATH="$DMCF_DEPS_PREFIX/lib:$DMCF_DEPS_PREFIX/lib/x86_64-linux-gnu:${LD_LIBRARY_PATH:-}"
fi
# Torch's CMake config derives its own nvcc flags from this list; without it, it probes the GPU.
export TORCH_CUDA_ARCH_LIST=${TORCH_CUDA_ARCH_LIST:-9.0}

rm -rf "$build"
mkdir -p "$build"
say "configuring $build against $torch_prefix"
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$prefix" \
  -DCMAKE_CUDA_COMPILER="$(command -v nvcc)" -DDMCF_WITH_CUDA=ON -DCMAKE_CUDA_ARCHITECTURES=90 \
  >"$build/configure.log" 2>&1 || {
  tail -n 40 "$build/configure.log" >&2
  fail "configure (log: $build/configure.log)"
}
grep "dmcf:" "$build/configure.log" || true

say "building dmcf_ops test_cuda_ops bench_cuda with $jobs jobs"
ninja -C "$build" -j "$jobs" dmcf_ops test_cuda_ops bench_cuda >"$build/build.log" 2>&1 || {
  grep -E "error|Error" "$build/build.log" | head -n 40 >&2
  tail -n 20 "$build/build.log" >&2
  fail "build (log: $build/build.log)"
}

say "running the CUDA tests"
set +e
"$build/bin/test_cuda_ops" 2>&1 | tee "$build/test_cuda_ops.log"
tests_rc=${PIPESTATUS[0]}
set -e
[ "$tests_rc" -eq 0 ] || fail "test_cuda_ops exited with $tests_rc"
if grep -q "no CUDA device: skipped" "$build/test_cuda_ops.log"; then fail "CUDA tests skipped on a GPU machine"; fi

say "running the GPU benchmark"
"$build/bin/bench_cuda" || fail "bench_cuda"
say "done"
