#!/usr/bin/env bash
# Installs what dmcf needs on Debian 12. Idempotent and quiet; fails loudly.
#   scripts/setup.sh              the Debian packages (LibTorch 1.13 among them)
#   scripts/setup.sh --torch pip  also pip's torch 2.11.0 (CUDA 13.0) in the project's virtual environment .venv,
#                                 the LibTorch 2.x build; prints its CMake prefix path. Its wheels are kept in
#                                 ~/.cache/dmcf/wheels (DMCF_WHEELS), so that a later .venv installs offline.
set -euo pipefail
cd "$(dirname "$0")/.."

torch_from=debian
case "${1:-}" in
  "") ;;
  --torch)
    torch_from=${2:-}
    [ "$torch_from" = pip ] || { echo "setup.sh: --torch: expected pip, got '${2:-}'" >&2; exit 2; }
    ;;
  *) echo "setup.sh: unexpected argument '$1' (usage: scripts/setup.sh [--torch pip])" >&2; exit 2 ;;
esac

packages=(
  build-essential cmake ninja-build ccache pkg-config
  libtorch-dev libopenblas0-pthread
  libeigen3-dev libhdf5-dev libnanoflann-dev libyaml-cpp-dev catch2
  nlohmann-json3-dev libmsgpack-cxx-dev libzstd-dev zlib1g-dev
  clang libclang-rt-14-dev
  python3-torch python3-numpy libgloo-dev
  libcairo2-dev libgif-dev fonts-dejavu-core libavcodec-dev libavformat-dev libswscale-dev
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -gt 0 ]; then
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  echo "setup.sh: installing ${missing[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  if ! $sudo apt-get update -qq >/tmp/dmcf-apt-update.log 2>&1; then
    cat /tmp/dmcf-apt-update.log >&2
    echo "setup.sh: apt-get update failed" >&2
    exit 1
  fi
  if ! $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/tmp/dmcf-apt-install.log 2>&1; then
    tail -n 40 /tmp/dmcf-apt-install.log >&2
    echo "setup.sh: apt-get install failed for: ${missing[*]}" >&2
    exit 1
  fi
fi

# LibTorch calls the system BLAS; the reference BLAS is ~20x slower than OpenBLAS here.
blas=$(readlink -f /usr/lib/x86_64-linux-gnu/libblas.so.3 2>/dev/null || true)
case "$blas" in
  *openblas*) ;;
  *) echo "setup.sh: libblas.so.3 is not OpenBLAS ($blas)" >&2; exit 1 ;;
esac

[ "$torch_from" = pip ] || exit 0

# pip's torch in .venv. The version the GPU machines run; PyPI's Linux wheel of it is the CUDA 13.0 build.
torch_version=2.11.0
venv=.venv
wheels=${DMCF_WHEELS:-$HOME/.cache/dmcf/wheels}
packages_pip=("torch==$torch_version" numpy)  # numpy: torch's tensor interop, which the Python tests use
have=$("$venv/bin/python" -c 'import numpy, torch; print(torch.__version__.split("+")[0])' 2>/dev/null || true)
if [ "$have" != "$torch_version" ]; then
  echo "setup.sh: installing torch==$torch_version into $venv (wheels in $wheels)" >&2
  [ -x "$venv/bin/python" ] || python3 -m venv "$venv" || { echo "setup.sh: python3 -m venv $venv failed" >&2; exit 1; }
  mkdir -p "$wheels"
  # The download keeps the wheels it already has (and may fail offline); the install reads only the folder.
  "$venv/bin/python" -m pip download -q -d "$wheels" "${packages_pip[@]}" >/tmp/dmcf-pip.log 2>&1 || true
  if ! "$venv/bin/python" -m pip install -q --no-index --find-links "$wheels" "${packages_pip[@]}" \
       >>/tmp/dmcf-pip.log 2>&1; then
    tail -n 20 /tmp/dmcf-pip.log >&2
    echo "setup.sh: pip could not install torch==$torch_version into $venv" >&2
    exit 1
  fi
fi
"$venv/bin/python" -c 'import torch; print(torch.utils.cmake_prefix_path)' 2>/dev/null
