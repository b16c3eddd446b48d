#!/usr/bin/env bash
# scripts/demo.sh --tiny against the built dmcf program: the outputs exist and results.json names both models
# with every metric. Usage: test_demo.sh SOURCE_DIR BUILD_DIR
set -euo pipefail
src=$1 build=$2
out=$(mktemp -d)/demo-output
trap 'rm -rf "$(dirname "$out")"' EXIT
bash "$src/scripts/demo.sh" --tiny --no-setup --build "$build" --out "$out" >"$out.log" 2>&1 || { tail -40 "$out.log"; exit 1; }
for f in results.md results.json metrics.png model.pt rollout.gif rollout.mp4 runs/dmcf/model runs/cconv/model; do
  [ -s "$out/$f" ] || { echo "missing $out/$f"; exit 1; }
done
/usr/bin/python3 - "$out/results.json" <<'PY'
import json, math, sys
models = json.load(open(sys.argv[1]))["models"]
for name in ("dmcf", "cconv", "advection"):
    assert name in models, f"results.json: no model {name} (has {sorted(models)})"
    for metric in ("mean_distance", "mse", "emd", "sinkhorn", "chamfer", "vel_kl", "max_density_error",
                   "momentum_drift", "ekin_error"):
        v = models[name][metric]
        assert isinstance(v, (int, float)) and math.isfinite(v), f"{name}.{metric} = {v}"
PY
grep -q "dmcf" "$out/results.md"
[ "$(head -c 6 "$out/rollout.gif")" = "GIF89a" ]
[ "$(head -c 8 "$out/rollout.mp4" | tail -c 4)" = "ftyp" ]  # an ISO media file: its first box
[ ! -e "$out.partial" ]
echo "demo_tiny: ok"
