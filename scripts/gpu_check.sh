#!/usr/bin/env bash
# The GPU check: one command for a machine with an NVIDIA GPU (H100 or H200) whose image has pip's torch 2.11.0
# (CUDA 13.0), nvcc, CMake and ninja, but none of Debian's -dev packages. Two steps:
#
#   scripts/gpu_check.sh --prepare [BUNDLE]   here, on a CPU machine set up with `scripts/setup.sh --torch pip`
#                                             (the GPU machines' torch): builds what the check runs against that
#                                             torch with the CUDA kernels (sm_90 + PTX) into BUNDLE (default
#                                             gpu-bundle, ignored by git): bin/, lib/ (libdmcf_ops.so and the
#                                             shared libraries the programs need beyond torch, CUDA and the C
#                                             runtime) and include/ (Eigen, nanoflann, Catch2: the fallback's).
#   scripts/gpu_check.sh [--bundle BUNDLE] [--logs DIR]
#                                             there: the stages below, with the bundle's programs when they load
#                                             on that machine; else it builds the operators from source
#                                             (tests/kernels/cuda/standalone, with the bundle's headers), checks them,
#                                             and exits 3 (the framework's stages did not run).
#
# Stages, each logged to DIR/NN-stage.log as it runs (default DIR gpu-check-logs; a run cut off at its limit
# still shows where it was): the [cuda] tests (every operator and both gradients against the CPU, a DMCF step
# GPU against CPU; a skipped test fails the check), demo data (dmcf generate, configs/data/demo.yaml),
# `dmcf train --device cuda` for 200 iterations of configs/demo.yaml, then that run's checkpoint resumed and its
# model rolled out on the CPU (device-independent files), `dmcf bench --device cuda` at 2,304 and 15,006
# particles (configs/wbc_sph.yaml), bench_cuda (DMCF step, a training iteration) and bench_cuda_ops (the
# operators beside the cuBLAS GEMM of the same dense shapes). Prints one table of the stages' times and the
# figures, and exits non-zero on any failure.
set -uo pipefail
cd "$(dirname "$0")/.." || exit 1

programs=(dmcf test_cuda_ops test_cuda_model bench_cuda bench_cuda_ops)
started=$(date +%s)
say() { echo "gpu_check: $* ($(($(date +%s) - started)) s)"; }
die() {
  echo "gpu_check: FAILED: $* ($(($(date +%s) - started)) s)" >&2
  exit 1
}

# The torch of the given interpreter: its lib folder and the CUDA libraries pip installed beside it.
torch_libs() {
  "$1" - <<'PY'
import glob, os, torch
site = os.path.dirname(os.path.dirname(torch.__file__))
dirs = [os.path.join(os.path.dirname(torch.__file__), "lib")]
dirs += sorted(d for d in glob.glob(os.path.join(site, "nvidia", "**", "lib"), recursive=True) if os.path.isdir(d))
print(":".join(dirs))
PY
}

# ---- --prepare: the bundle, built here ---------------------------------------------------------------------
prepare() {
  local bundle=${1:-gpu-bundle} build=build-gpu-bundle python=.venv/bin/python
  [ -x "$python" ] || die "$python not found: run scripts/setup.sh --torch pip first"
  local prefix
  prefix=$("$python" -c 'import torch; print(torch.utils.cmake_prefix_path)' 2>/dev/null) || die "$python cannot import torch"
  say "configuring $build against $prefix"
  cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$prefix" -DDMCF_WITH_CUDA=ON \
    -DDMCF_NATIVE=OFF -DDMCF_WITH_VIDEO=OFF >"$build.configure.log" 2>&1 || {
    tail -n 30 "$build.configure.log" >&2
    die "configure (log: $build.configure.log)"
  }
  say "building ${programs[*]}"
  ninja -C "$build" "${programs[@]}" >"$build.build.log" 2>&1 || {
    grep -E "error" "$build.build.log" | head -n 30 >&2
    die "build (log: $build.build.log)"
  }
  rm -rf "$bundle"
  mkdir -p "$bundle/bin" "$bundle/lib" "$bundle/include"
  for p in "${programs[@]}"; do cp "$build/bin/$p" "$bundle/bin/"; done
  cp "$build/lib/libdmcf_ops.so" "$bundle/lib/"
  # Shared libraries beyond torch's and CUDA's (which the GPU machine's torch brings) and the C runtime.
  local torch_dir
  torch_dir=$(torch_libs "$python")
  LD_LIBRARY_PATH=$torch_dir ldd "$bundle"/bin/* "$bundle/lib/libdmcf_ops.so" | awk '/=> \//{print $3}' | sort -u |
    grep -Ev '/(site-packages|cuda[^/]*)/|/(libc|libm|libdl|librt|libpthread|libutil|libresolv|ld-linux[^/]*|libstdc\+\+|libgcc_s|libgomp)\.so' |
    while read -r lib; do cp -L "$lib" "$bundle/lib/"; done
  strip --strip-unneeded "$bundle"/bin/* "$bundle"/lib/*.so* 2>/dev/null || true
  for h in /usr/include/eigen3/Eigen /usr/include/nanoflann.hpp /usr/include/catch2; do
    [ -e "$h" ] || die "$h not found (scripts/setup.sh installs it)"
  done
  mkdir -p "$bundle/include/eigen3"
  cp -r /usr/include/eigen3/Eigen "$bundle/include/eigen3/"  # not unsupported/: the operators use none of it
  cp -r /usr/include/nanoflann.hpp /usr/include/catch2 "$bundle/include/"
  "$python" -c 'import torch; print(torch.__version__)' >"$bundle/TORCH_VERSION"
  say "bundle $bundle: $(du -sh "$bundle" | cut -f1), $(ls "$bundle/lib" | wc -l) libraries; carry it to the GPU machine"
}

if [ "${1:-}" = "--prepare" ]; then
  prepare "${2:-}"
  exit 0
fi

# ---- the check, on the GPU machine -------------------------------------------------------------------------
bundle=gpu-bundle logs=gpu-check-logs
while (($#)); do
  case $1 in
    --bundle) bundle=${2:?--bundle needs a folder} ;;
    --logs) logs=${2:?--logs needs a folder} ;;
    *) echo "gpu_check: unexpected argument '$1' (usage: scripts/gpu_check.sh [--prepare [BUNDLE] | --bundle B --logs D])" >&2
       exit 2 ;;
  esac
  shift 2
done
rm -rf "$logs"
mkdir -p "$logs"
exec > >(tee "$logs/gpu_check.log") 2>&1
python=${PYTHON:-python3}
command -v nvidia-smi >/dev/null && nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader
"$python" -c 'import torch, sys
if not torch.cuda.is_available(): sys.exit("gpu_check: torch sees no CUDA device")
print("gpu_check: torch", torch.__version__, "CUDA", torch.version.cuda, "on", torch.cuda.get_device_name(0))' ||
  die "no CUDA device visible to $python's torch"
torch_dirs=$(torch_libs "$python") || die "$python: torch's library folders not found"
bundle_lib=$(cd "$bundle/lib" 2>/dev/null && pwd) || bundle_lib=""
export LD_LIBRARY_PATH="${bundle_lib:+$bundle_lib:}$torch_dirs${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-8}

declare -a stage_rows=()
failed=0
n=0
# stage NAME TIMEOUT_S COMMAND...: runs it with its log, records its time and status.
stage() {
  local name=$1 limit=$2
  shift 2
  n=$((n + 1))
  local log
  log=$(printf '%s/%02d-%s.log' "$logs" "$n" "$name")
  say "stage $name: $*"
  local t0 rc
  t0=$(date +%s)
  timeout "$limit" "$@" >"$log" 2>&1
  rc=$?
  local dt=$(($(date +%s) - t0))
  if [ "$rc" = 0 ] && grep -q "no CUDA device: skipped" "$log"; then rc=skipped; fi
  stage_rows+=("| $name | $dt | $([ "$rc" = 0 ] && echo ok || echo "FAILED ($rc)") |")
  tail -n 25 "$log"
  [ "$rc" = 0 ] || failed=1
  return 0
}

summary() {
  echo
  echo "| stage | seconds | result |"
  echo "|---|---|---|"
  printf '%s\n' "${stage_rows[@]}"
  echo
  echo "total: $(($(date +%s) - started)) s; logs in $logs"
}

if [ -x "$bundle/bin/dmcf" ] && "$bundle/bin/dmcf" version >"$logs/00-version.log" 2>&1 &&
   grep -q "devices: .* sees [1-9][0-9]* CUDA device" "$logs/00-version.log"; then
  cat "$logs/00-version.log"
  bin=$bundle/bin
  work=$(mktemp -d)
  stage cuda_ops 240 "$bin/test_cuda_ops"
  stage cuda_model 240 "$bin/test_cuda_model"
  stage demo_data 240 "$bin/dmcf" generate --config configs/data/demo.yaml --out "$work/demo"
  stage train_cuda 300 "$bin/dmcf" train --device cuda --config configs/demo.yaml --data "$work/demo" \
    --set train.iterations=200 --out "$work/run"
  stage resume_cpu 240 "$bin/dmcf" train --device cpu --config configs/demo.yaml --data "$work/demo" \
    --set train.iterations=201 --out "$work/run" --resume
  stage rollout_cpu 240 "$bin/dmcf" rollout --device cpu --model "$work/run/model" --data "$work/demo" \
    --steps 50 --out "$work/rollout-cpu"
  stage rollout_cuda 240 "$bin/dmcf" rollout --device cuda --model "$work/run/model" --data "$work/demo" \
    --steps 50 --out "$work/rollout-cuda"
  stage bench_cuda_cli 240 "$bin/dmcf" bench --device cuda --config configs/wbc_sph.yaml --particles 2304,15006 \
    --steps 20 --sph-frames 0
  stage bench_cuda 300 "$bin/bench_cuda"
  stage bench_cuda_ops 300 "$bin/bench_cuda_ops"
  summary
  echo
  for f in "$logs"/*-train_cuda.log "$logs"/*-bench_cuda_cli.log "$logs"/*-bench_cuda.log "$logs"/*-bench_cuda_ops.log; do
    [ -f "$f" ] && { echo "== $(basename "$f")"; grep -E '^\||it/s|trained' "$f"; }
  done
  rm -rf "$work"
  exit "$failed"
fi

# The bundle is missing or does not load here: the operators alone, built from source.
echo "gpu_check: the bundle's programs do not run here ($bundle; $(head -c 400 "$logs/00-version.log" 2>/dev/null))"
command -v nvcc >/dev/null || export PATH="/usr/local/cuda/bin:$PATH"
command -v nvcc >/dev/null || die "nvcc not found (PATH, /usr/local/cuda/bin)"
prefix=$("$python" -c 'import torch; print(torch.utils.cmake_prefix_path)')
standalone="build-gpu-standalone"
rm -rf "$standalone"
stage configure_ops 120 cmake -S tests/kernels/cuda/standalone -B "$standalone" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_CUDA_COMPILER="$(command -v nvcc)" -DDMCF_WITH_CUDA=ON \
  -DDMCF_DEPS_INCLUDE="$(cd "$bundle/include" 2>/dev/null && pwd)"
stage build_ops 400 ninja -C "$standalone" dmcf_ops test_cuda_ops bench_cuda_ops
stage cuda_ops 240 "$standalone/bin/test_cuda_ops"
stage bench_cuda_ops 300 "$standalone/bin/bench_cuda_ops"
summary
[ "$failed" = 0 ] || exit 1
echo "gpu_check: operators checked; the framework's stages did not run (the bundle did not load)"
exit 3
