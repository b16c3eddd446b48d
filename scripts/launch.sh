#!/usr/bin/env bash
# Starts the local ranks of a data-parallel run with torchrun's environment (RANK, LOCAL_RANK, WORLD_SIZE,
# LOCAL_WORLD_SIZE, MASTER_ADDR, MASTER_PORT), forwards SIGINT/SIGTERM to them, waits, and exits non-zero if any
# failed (with the first failure's status).
#
#   scripts/launch.sh --nproc N [--nnodes M --node-rank K --master-addr HOST] [--master-port P] -- dmcf train ...
#
# One machine: --nproc N. Several machines: run it on each with the same --nnodes, --nproc, --master-addr (an
# address of node 0 that every node reaches) and --master-port, and --node-rank 0 .. M-1; rank 0 (node 0's
# first process) hosts the store. Each process gets OMP_NUM_THREADS = cores / N unless OMP_NUM_THREADS is set.
# After the first failure the other ranks stop on their own (DMCF_DIST_TIMEOUT, default 60 s); any still
# running DMCF_DIST_TIMEOUT + 30 s later are killed. torchrun starts dmcf's ranks the same way where it is
# installed (pip's torch): `torchrun --no-python --nproc-per-node N dmcf train ...`.
set -uo pipefail

usage() {
  sed -n '6p' "$0" | sed 's/^#   /usage: /' >&2
  exit 2
}

nproc=1 nnodes=1 node_rank=0 master_addr=127.0.0.1 master_port=${MASTER_PORT:-29500}
while (($#)); do
  case $1 in
    --nproc) nproc=${2:-} ;;
    --nnodes) nnodes=${2:-} ;;
    --node-rank) node_rank=${2:-} ;;
    --master-addr) master_addr=${2:-} ;;
    --master-port) master_port=${2:-} ;;
    --) shift; break ;;
    -h|--help) usage ;;
    *) echo "launch.sh: unexpected argument '$1'" >&2; usage ;;
  esac
  (($# >= 2)) || { echo "launch.sh: $1 needs a value" >&2; usage; }
  shift 2
done
(($#)) || { echo "launch.sh: no command after --" >&2; usage; }
for v in nproc nnodes master_port; do
  [[ ${!v} =~ ^[1-9][0-9]*$ ]] || { echo "launch.sh: --${v//_/-}: expected an integer >= 1, got '${!v}'" >&2; exit 2; }
done
[[ $node_rank =~ ^[0-9]+$ ]] && ((node_rank < nnodes)) ||
  { echo "launch.sh: --node-rank: expected an integer in [0, $((nnodes - 1))], got '$node_rank'" >&2; exit 2; }

cores=$(getconf _NPROCESSORS_ONLN 2>/dev/null || echo 1)
threads=${OMP_NUM_THREADS:-$((cores / nproc > 0 ? cores / nproc : 1))}
grace=$((${DMCF_DIST_TIMEOUT:-60} + 30))

set -m  # each rank in its own process group: SIGINT is not ignored in background jobs, and is forwarded below
declare -A rank_of=()
for ((local = 0; local < nproc; local++)); do
  RANK=$((node_rank * nproc + local)) LOCAL_RANK=$local WORLD_SIZE=$((nnodes * nproc)) LOCAL_WORLD_SIZE=$nproc \
    GROUP_RANK=$node_rank MASTER_ADDR=$master_addr MASTER_PORT=$master_port OMP_NUM_THREADS=$threads "$@" &
  rank_of[$!]=$((node_rank * nproc + local))
done

forward() { for pid in "${!rank_of[@]}"; do kill -s "$1" "$pid" 2>/dev/null; done; }
trap 'forward INT' INT
trap 'forward TERM' TERM

status=0 timer=
while ((${#rank_of[@]})); do
  finished=
  wait -n -p finished
  code=$?
  [[ -n ${finished:-} ]] || continue  # woken by a forwarded signal
  if [[ $finished == "$timer" ]]; then
    echo "launch.sh: ranks ${rank_of[*]} still running ${grace} s after the first failure: killing them" >&2
    forward KILL
    continue
  fi
  rank=${rank_of[$finished]}
  unset "rank_of[$finished]"
  if ((code != 0 && status == 0)); then
    status=$code
    echo "launch.sh: rank $rank exited with status $code" >&2
    if ((${#rank_of[@]})); then
      sleep "$grace" &
      timer=$!
    fi
  fi
done
[[ -z $timer ]] || kill "$timer" 2>/dev/null
exit "$status"
