#!/usr/bin/env bash
# check_layers.py catches what it is for: an include that runs back up, a folder in no layer, a long file.
set -euo pipefail
check=$1
tree=$(mktemp -d)
trap 'rm -rf "$tree"' EXIT
mkdir -p "$tree/src/models" "$tree/src/config" "$tree/kernels"
echo '#include "models/step_model.h"' >"$tree/src/config/config.h"
python3 "$check" "$tree"
echo '#include "config/config.h"' >"$tree/src/models/model.h"
out=$(python3 "$check" "$tree" || true)
grep -q "src/models/model.h: includes config/, which is not below models/" <<<"$out"
rm "$tree/src/models/model.h"
mkdir "$tree/src/newfolder"
out=$(python3 "$check" "$tree" || true)
grep -q "src/newfolder: not in a layer" <<<"$out"
rmdir "$tree/src/newfolder"
seq 701 >"$tree/kernels/long.h"
out=$(python3 "$check" "$tree" || true)
grep -q "kernels/long.h: 701 lines, more than 700" <<<"$out"
echo "check_layers.py: all violations caught"
