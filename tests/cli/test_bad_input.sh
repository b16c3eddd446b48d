#!/usr/bin/env bash
# Every subcommand on bad input: a non-zero exit and one line on stderr naming what is wrong, with no LibTorch
# backtrace ("Exception raised from", "frame #") or TorchScript traceback, and no output left behind.
# Usage: test_bad_input.sh SOURCE_DIR BUILD_DIR
set -euo pipefail
src=$1 build=$2
dmcf="$build/bin/dmcf"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
fail() { echo "FAILED: $*"; exit 1; }

echo "not a model" > text.pt
echo "not: [a config" > bad.yaml
mkdir -p ckpt && echo "junk" > ckpt/ckpt.index && echo "junk" > ckpt/ckpt.data-00000-of-00001
cfg="$src/configs/demo.yaml"
canyon="$src/tests/data/external/dmcf/canyon.msgpack.zst"

# bad EXPECTED ARGS...: the command fails with one line that contains EXPECTED.
bad() {
  local expected=$1
  shift
  local status=0
  "$dmcf" "$@" >stdout.txt 2>err.txt || status=$?
  [ "$status" != 0 ] || fail "dmcf $*: exit 0"
  [ "$(wc -l <err.txt)" = 1 ] || fail "dmcf $*: $(wc -l <err.txt) lines on stderr: $(head -c 2000 err.txt)"
  grep -q "^dmcf $1: error: .*$expected" err.txt || fail "dmcf $*: expected '$expected', got: $(cat err.txt)"
  if grep -q "Exception raised from\|frame #\|Traceback" err.txt; then fail "dmcf $*: a trace: $(cat err.txt)"; fi
  if compgen -G "out*" >/dev/null; then fail "dmcf $*: left output $(compgen -G "out*")"; fi
  echo "dmcf $1 ($expected): ok"
}

bad "no such file" inspect nothing.h5
bad "no such file" convert nothing.h5 out
bad "bad.yaml" generate --config bad.yaml --out out
bad "bad.yaml" summary --config bad.yaml
bad "cannot create the directory" init --config "$cfg" --out text.pt/out
bad "ckpt" import-tf --checkpoint ckpt --config "$src/configs/liquid3d.yaml" --out out
bad "nothing" train --config "$cfg" --data nothing --out out
bad "text.pt" rollout --model text.pt --data "$canyon" --out out
bad "text.pt" evaluate --model text.pt --data "$canyon" --out out
bad "text.pt" export --model text.pt --out out
bad "nothing.h5" render --rollout nothing.h5 --out out.gif
bad "bad.yaml" bench --config bad.yaml
# A model file for another dimension than the data's: a LibTorch-free message.
"$dmcf" init --config "$cfg" --out m2d.pt >/dev/null
bad "2D model" rollout --model m2d.pt --data "$canyon" --out out

# --device: another form is a usage error (exit 2); a GPU this build cannot use exits 2 with one line naming
# the device asked for and what LibTorch sees, before anything is read or written.
status=0
"$dmcf" bench --config "$cfg" --device gpu >/dev/null 2>err.txt || status=$?
[ "$status" = 2 ] && grep -q "^dmcf bench: --device: expected auto, cpu, cuda or cuda:N, got 'gpu'" err.txt ||
  fail "bench --device gpu: exit $status: $(cat err.txt)"
devices=$("$dmcf" version | sed -n 's/^devices: //p')
[ -n "$devices" ] || fail "dmcf version names no devices"
case $devices in
  *"sees no CUDA device" | *"built without CUDA" | *"without its CUDA kernels"*)
    for args in "bench --config $cfg" "train --config $cfg --data $canyon --out out" \
                "rollout --model text.pt --data $canyon --out out" "evaluate --model text.pt --data $canyon --out out"; do
      for device in cuda cuda:1; do
        status=0
        # shellcheck disable=SC2086
        "$dmcf" $args --device $device >stdout.txt 2>err.txt || status=$?
        cmd=${args%% *}
        [ "$status" = 2 ] || fail "dmcf $args --device $device: exit $status: $(cat err.txt)"
        [ "$(wc -l <err.txt)" = 1 ] || fail "dmcf $args --device $device: $(wc -l <err.txt) lines: $(cat err.txt)"
        grep -qxF "dmcf $cmd: error: --device $device: $devices" err.txt ||
          fail "dmcf $args --device $device: $(cat err.txt)"
        if compgen -G "out*" >/dev/null; then fail "dmcf $args --device $device: left output"; fi
      done
    done
    echo "--device cuda without a GPU ($devices): ok"
    ;;
esac

# Missing parent directories of an output are made.
"$dmcf" init --config "$cfg" --out a/b/m.pt >/dev/null || fail "init into a new directory"
[ -f a/b/m.pt ] || fail "init did not write a/b/m.pt"
echo "bad input: ok"
