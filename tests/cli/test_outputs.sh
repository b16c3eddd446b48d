#!/usr/bin/env bash
# One policy for every command that writes: an existing output is refused (one line naming it and --overwrite,
# exit 1, the old output untouched), --overwrite replaces it whole (nothing of the old one survives), missing
# parent directories are made, and SIGINT/SIGTERM remove the partial output and say so.
# Usage: test_outputs.sh SOURCE_DIR BUILD_DIR
set -euo pipefail
src=$1 build=$2
dmcf="$build/bin/dmcf"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
fail() { echo "FAILED: $*"; exit 1; }

tiny="$src/configs/data/tiny.yaml"
train_sets=(--set train.iterations=1 --set train.validation_steps=2 --set train.checkpoint_every=1)

# check NAME OUT ARGS...: the command writes OUT into a new parent directory; again it is refused and OUT is
# unchanged; with --overwrite it replaces OUT whole.
check() {
  local name=$1 out=$2
  shift 2
  "$dmcf" "$@" >/dev/null 2>"$work/err" || fail "$name: first run: $(cat "$work/err")"
  [ -e "$out" ] || fail "$name: no $out"
  if [ -d "$out" ]; then touch "$out/old-marker"; fi
  local before
  before=$(find "$out" -type f -exec md5sum {} + | sort)
  if "$dmcf" "$@" >/dev/null 2>"$work/err"; then fail "$name: an existing $out was not refused"; fi
  [ "$(wc -l <"$work/err")" = 1 ] || fail "$name: refusal not one line: $(cat "$work/err")"
  grep -q -- "$out.*--overwrite" "$work/err" || fail "$name: refusal does not name $out and --overwrite: $(cat "$work/err")"
  [ "$(find "$out" -type f -exec md5sum {} + | sort)" = "$before" ] || fail "$name: the refused run changed $out"
  "$dmcf" "$@" --overwrite >/dev/null 2>"$work/err" || fail "$name: --overwrite: $(cat "$work/err")"
  [ ! -e "$out/old-marker" ] || fail "$name: --overwrite kept files of the old output"
  if ls -a "$(dirname "$out")" | grep -q "partial\|replaced"; then fail "$name: temporaries left: $(ls -a "$(dirname "$out")")"; fi
  echo "$name: ok"
}

check generate new/data generate --config "$tiny" --out new/data
check convert new2/dmcf convert new/data new2/dmcf --to dmcf
check init m/model.pt init --config "$src/configs/demo.yaml" --out m/model.pt
check train runs/r train --config "$src/configs/demo.yaml" --data new/data --out runs/r --device cpu "${train_sets[@]}"
check rollout out/r rollout --model runs/r/model --data new/data --steps 10 --device cpu --out out/r
check evaluate out/e evaluate --model runs/r/model --data new/data --steps 10 --emd-every 5 --sinkhorn-every 5 --device cpu --out out/e
check export out/x/model.pt export --model runs/r/model --out out/x/model.pt
check render out/a/r.gif render --rollout out/r/rollout.h5 --out out/a/r.gif
check import-tf out/tf/m.pt import-tf --checkpoint "$src/tests/data/external/dmcf/Liquid3d" \
  --config "$src/configs/liquid3d.yaml" --out out/tf/m.pt

# convert refuses a destination that holds its source, even with --overwrite.
if "$dmcf" convert new/data new --overwrite 2>"$work/err"; then fail "convert into the source's parent"; fi
grep -q "holds the source" "$work/err" || fail "convert into the source's parent: $(cat "$work/err")"
[ -f new/data/metadata.json ] || [ -n "$(ls new/data)" ] || fail "the source was touched"

# interrupt SIGNAL CODE OUT ARGS...: the signal arrives while OUT's temporary exists; the command exits CODE,
# says so in one line, and neither OUT nor its temporary remains.
interrupt() {
  local sig=$1 code=$2 out=$3
  shift 3
  "$dmcf" "$@" >/dev/null 2>"$work/err" &
  local pid=$! k
  for k in $(seq 600); do
    if compgen -G "$out.partial-*" >/dev/null; then break; fi
    sleep 0.05
  done
  compgen -G "$out.partial-*" >/dev/null || fail "$*: no temporary appeared"
  kill -s "$sig" "$pid"
  local status=0
  wait "$pid" || status=$?
  [ "$status" = "$code" ] || fail "$* after SIG$sig: exit $status, expected $code ($(cat "$work/err"))"
  grep -q "^dmcf: interrupted by SIG$sig; removed the partial output .*$(basename "$out").partial-$pid" "$work/err" ||
    fail "$* after SIG$sig: $(cat "$work/err")"
  if compgen -G "$out*" >/dev/null; then fail "$* after SIG$sig: left $(compgen -G "$out*")"; fi
  echo "SIG$sig during $1: ok"
}
sed 's/^frames: 24$/frames: 4000/' "$tiny" > long.yaml
interrupt INT 130 gen/long generate --config long.yaml --out gen/long
interrupt TERM 143 gen/long generate --config long.yaml --out gen/long
echo "outputs: ok"
