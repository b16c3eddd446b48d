#!/usr/bin/env bash
# `dmcf bench` end to end at a tiny size: the scene's spacing (default half the finest search radius, or
# --spacing), the device (--device), one row per size with model and SPH times, and a bad --spacing refused by
# name with exit 2.
# Usage: test_bench.sh SOURCE_DIR BUILD_DIR
set -euo pipefail
src=$1 build=$2
dmcf="$build/bin/dmcf"
out=$("$dmcf" bench --config "$src/configs/wbc_sph.yaml" --particles 40,90 --steps 1 --sph-frames 1 --threads 1)
grep -q "spacing 0.005," <<<"$out" || { echo "default spacing not radius/2: $out"; exit 1; }
[ "$(grep -cE '^\| [0-9]+ \| [0-9]+ \| [0-9.]+ \| [0-9.]+ \| [0-9.]+ \|$' <<<"$out")" = 2 ] || { echo "rows: $out"; exit 1; }
out=$("$dmcf" bench --config "$src/configs/wbc_sph.yaml" --particles 40 --steps 1 --sph-frames 0 --spacing 0.01 \
  --device cpu)
grep -q "spacing 0.01," <<<"$out" || { echo "--spacing not used: $out"; exit 1; }
grep -q "model on cpu," <<<"$out" || { echo "--device cpu not used: $out"; exit 1; }
grep -qE '^\| [0-9]+ \| [0-9]+ \| [0-9.]+ \| - \| - \|$' <<<"$out" || { echo "row without SPH: $out"; exit 1; }
set +e
err=$("$dmcf" bench --config "$src/configs/wbc_sph.yaml" --spacing 0 2>&1 >/dev/null)
code=$?
set -e
[ "$code" = 2 ] || { echo "--spacing 0: exit $code"; exit 1; }
grep -q -- "--spacing" <<<"$err" || { echo "--spacing 0: $err"; exit 1; }
echo "dmcf bench: ok"
