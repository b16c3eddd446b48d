#!/usr/bin/env bash
# Installs the system packages dmcf needs on Debian 12. Idempotent and quiet; fails loudly.
set -euo pipefail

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
