#!/usr/bin/env bash
# The published Liquid3d model on the published canyon scene, as a user runs them: import-tf, then rollout and
# evaluate on the single data file (its own split; no dt or gravity in it: the model's stand in), --dt that
# differs from the model's is a warning, and over the first frames (a free fall) the model stays as close to
# the ground truth as plain advection.
# Usage: test_published_model.sh SOURCE_DIR BUILD_DIR
set -euo pipefail
src=$1 build=$2
dmcf="$build/bin/dmcf"
ext="$src/tests/data/external/dmcf"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAILED: $*"; exit 1; }

"$dmcf" import-tf --checkpoint "$ext/Liquid3d" --config "$src/configs/liquid3d.yaml" --out "$work/m.pt" >/dev/null
"$dmcf" rollout --model "$work/m.pt" --data "$ext/canyon.msgpack.zst" --steps 2 --out "$work/r" \
  >"$work/out" 2>"$work/err" || fail "rollout: $(cat "$work/err")"
grep -q "1 trajectories, 2 predicted frames" "$work/out" || fail "rollout: $(cat "$work/out")"
[ ! -s "$work/err" ] || fail "rollout with the model's dt printed: $(cat "$work/err")"

"$dmcf" rollout --model "$work/m.pt" --data "$ext/canyon.msgpack.zst" --steps 1 --dt 0.01 --out "$work/r2" \
  >/dev/null 2>"$work/err" || fail "rollout --dt 0.01: $(cat "$work/err")"
grep -q "^warning: m.pt steps dt = 0.02.*0.01.* s apart" "$work/err" || fail "no dt warning: $(cat "$work/err")"

"$dmcf" evaluate --model "$work/m.pt" --label dmcf --baseline advection --data "$ext/canyon.msgpack.zst" \
  --steps 3 --emd-every 3 --sinkhorn-every 3 --out "$work/e" >/dev/null 2>"$work/err" || fail "evaluate: $(cat "$work/err")"
/usr/bin/python3 - "$work/e/results.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
m = r["models"]
assert r["evaluation"]["split"] == "canyon", r["evaluation"]["split"]
assert abs(r["evaluation"]["dt"] - 0.02) < 1e-12, r["evaluation"]["dt"]
d, a = m["dmcf"]["mean_distance"], m["advection"]["mean_distance"]
assert 0 < d < 1.02 * a, f"the published model ({d}) is further off than advection ({a})"
PY
echo "published model on the canyon scene: ok"
