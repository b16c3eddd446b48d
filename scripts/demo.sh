#!/usr/bin/env bash
# The main job in one command: system packages, build, the small demo data set (SPH), training of the demo
# DMCF model and the demo CConv baseline, their evaluation on the demo test split beside the no-network
# baseline (advection with gravity), TorchScript export of the DMCF model and an animation of its rollout.
# Everything lands in demo-output/: results.md, results.json, metrics.png, model.pt, rollout.gif, rollout.mp4,
# runs/.
#
# Usage: scripts/demo.sh [--out DIR] [--build DIR] [--data DIR] [--tiny] [--no-setup]
#   --tiny       seconds instead of minutes: a tiny data set and a few iterations (what the test suite runs)
#   --no-setup   skip scripts/setup.sh and the build; use the dmcf program already in the build directory
set -euo pipefail
cd "$(dirname "$0")/.."

out=demo-output build=build data="" tiny=0 setup=1
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    --data) data=$2; shift 2 ;;
    --tiny) tiny=1; shift ;;
    --no-setup) setup=0; shift ;;
    -h|--help) sed -n '2,10p' "$0"; exit 0 ;;
    *) echo "demo.sh: unexpected argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done

start=$(date +%s)
step() { printf '\n== %s (%ds)\n' "$1" $(( $(date +%s) - start )) >&2; }

if [ "$setup" = 1 ]; then
  step "setup and build"
  bash scripts/setup.sh
  generator=()
  [ -f "$build/CMakeCache.txt" ] || ! command -v ninja >/dev/null || generator=(-G Ninja)
  cmake -S . -B "$build" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release >/dev/null
  cmake --build "$build" -j "$(nproc)" --target dmcf
fi
dmcf="$build/bin/dmcf"
[ -x "$dmcf" ] || { echo "demo.sh: $dmcf not found (build first, or drop --no-setup)" >&2; exit 1; }

# Work in a temporary sibling and rename at the end: a failed demo leaves no half-written demo-output.
work="$out.partial"
rm -rf "$work"
mkdir -p "$work"
trap 'echo "demo.sh: failed; partial results in $work" >&2' ERR

recipe=configs/data/demo.yaml
sets=()
if [ "$tiny" = 1 ]; then
  recipe=configs/data/tiny.yaml
  sets=(--set train.iterations=3 --set train.validation_steps=5 --set train.checkpoint_every=3)
  [ -n "$data" ] || data="$work/data"
fi
[ -n "$data" ] || data=data/demo

if [ ! -d "$data" ]; then
  step "generating the demo data set ($recipe -> $data)"
  "$dmcf" generate --config "$recipe" --out "$data"
fi

step "training the demo DMCF model (configs/demo.yaml)"
"$dmcf" train --config configs/demo.yaml --data "$data" --out "$work/runs/dmcf" "${sets[@]}"
step "training the demo CConv baseline (configs/cconv_demo.yaml)"
"$dmcf" train --config configs/cconv_demo.yaml --data "$data" --out "$work/runs/cconv" "${sets[@]}"

step "evaluating on the test split"
# Exact EMD takes ~1 s a frame at the demo's 900 particles: every 10th frame (and the last) keeps the
# evaluation at minutes.
"$dmcf" evaluate --model "$work/runs/dmcf/model" --label dmcf --model "$work/runs/cconv/model" --label cconv \
  --baseline advection --data "$data" --split test --emd-every 10 --out "$work/eval"
cp "$work/eval/results.md" "$work/eval/results.json" "$work/eval/metrics.png" "$work/"

step "exporting the DMCF model to TorchScript"
"$dmcf" export --model "$work/runs/dmcf/model" --out "$work/model.pt"

step "rendering the DMCF rollout"
"$dmcf" render --rollout "$work/eval/dmcf/rollout.h5" --out "$work/rollout.gif"
"$dmcf" render --rollout "$work/eval/dmcf/rollout.h5" --out "$work/rollout.mp4"

rm -rf "$out"
mv "$work" "$out"
step "done: $out"
cat "$out/results.md"
