#!/usr/bin/env bash
# Every model config (configs/*.yaml, configs/ablations/*.yaml) works as shipped, through the program as users
# run it: `dmcf summary` prints its parameter count, `dmcf init` writes a model file, and `dmcf bench` loads
# that file and runs model steps on a tiny tank.
# Usage: test_model_configs.sh SOURCE_DIR BUILD_DIR
set -euo pipefail
src=$1 build=$2
dmcf="$build/bin/dmcf"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
count=0
for config in "$src"/configs/*.yaml "$src"/configs/ablations/*.yaml; do
  name=${config#"$src"/}
  fail() { echo "$name: $1"; exit 1; }
  out=$("$dmcf" summary --config "$config" 2>&1) || fail "dmcf summary failed: $out"
  grep -qE '^parameters: [1-9][0-9]*$' <<<"$out" || fail "dmcf summary printed no parameter count: $out"
  model="$tmp/$count/model.pt"
  mkdir -p "$tmp/$count"
  out=$("$dmcf" init --config "$config" --out "$model" 2>&1) || fail "dmcf init failed: $out"
  [ -s "$model" ] || fail "dmcf init wrote no model file: $out"
  out=$("$dmcf" bench --model "$model" --particles 40 --steps 1 --sph-frames 0 --threads 1 2>&1) ||
    fail "dmcf bench (one model step) failed: $out"
  grep -qE '^\| [0-9]+ \| [0-9]+ \| [0-9.]+ \| - \| - \|$' <<<"$out" || fail "dmcf bench printed no row: $out"
  count=$((count + 1))
done
[ "$count" -ge 15 ] || { echo "only $count model configs found"; exit 1; }
echo "$count model configs: summary, init and a model step: ok"
