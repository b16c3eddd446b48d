#!/usr/bin/env bash
# Training from disk within a memory budget: peak RSS and iteration time of `dmcf train`
# (configs/cconv_demo.yaml) on a synthetic data set of about 8 GB (168 trajectories x 1,000 frames x 6,000
# particles, 2D positions, LagrangeBench's layout), read on demand with data.cache_mb=512, against the same run
# on a quarter of it (2 GB) from disk and in memory (data.cache_mb=all); 2 ranks against 1; and the demo data
# set with and without the budget. The data sets are written into WORK and deleted at the end.
#
#   benchmarks/train/bench_data.sh [BUILD_DIR] [WORK]    (defaults: build, /tmp/dmcf-bench-data)
#
# Then two runs long enough to fill a 32 MB cache, at 2 and 8 GB: the bound, reached.
# The runs alternate, ROUNDS times (default 3): shared machines drift by tens of percent between minutes. A
# run's time is the median of its iterations after the first two (metrics.csv); the table gives the median of
# the rounds and its ratio to the same data in memory. With permission to write /proc/sys/vm/drop_caches, the
# 8 GB run is also made with the page cache dropped first (reads from the disk itself).
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build} work=${2:-/tmp/dmcf-bench-data}
iterations=${ITERATIONS:-20} rounds=${ROUNDS:-3}
dmcf=$build/bin/dmcf
export OMP_WAIT_POLICY=passive
mkdir -p "$work"
trap 'rm -rf "$work"' EXIT

"$build/bin/bench_synthetic_data" --out "$work/synthetic" --trajectories "${TRAJECTORIES:-168}" --frames 1000 \
  --particles 6000 2>/dev/null
du -sh "$work/synthetic" >&2
demo=data/demo
if [[ ! -d $demo ]]; then
  "$dmcf" generate --config configs/data/demo.yaml --out "$work/demo" >/dev/null
  demo=$work/demo
fi
drop_caches() { (sync && echo 1 >/proc/sys/vm/drop_caches) 2>/dev/null; }

# run NAME NPROC DATA SETTINGS...: trains into WORK/run; appends "NAME|SETTINGS|peak RSS per rank|median ms" to
# WORK/results (or the failure).
run() {
  local name=$1 nproc=$2 data=$3
  shift 3
  local out=$work/run sets=() rss=$work/rss status=0
  for s in "$@"; do sets+=(--set "$s"); done
  rm -rf "$out" "$rss"
  local train=(/usr/bin/time -a -o "$rss" -f "%M" "$dmcf" train --config configs/cconv_demo.yaml --data "$data"
               --out "$out" --set "train.iterations=$iterations" --set train.validate_every=0 "${sets[@]}")
  if ((nproc == 1)); then
    "${train[@]}" --threads 2 >/dev/null 2>"$work/log" || status=$?
  else
    OMP_NUM_THREADS=1 scripts/launch.sh --nproc "$nproc" -- "${train[@]}" --threads 1 >/dev/null 2>"$work/log" ||
      status=$?
  fi
  if ((status)); then
    echo "$name|$*|failed (exit $status): $(tail -n 1 "$work/log")|" >>"$work/results"
    return
  fi
  local peak ms held
  peak=$(awk '{ s = s (s ? " + " : "") sprintf("%.0f", $1 / 1024) } END { print s " MB" }' "$rss")
  ms=$(tail -n +4 "$out/metrics.csv" | cut -d, -f7 | sort -g |
       awk '{ a[NR] = $1 } END { printf "%.1f", 1000 * (NR % 2 ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2) }')
  held=$(grep -o 'frame cache: [0-9.]* MB held' "$work/log" | grep -o '[0-9.]* MB' || true)
  echo "$name|$*|$peak|$ms|$held" >>"$work/results"
  rm -rf "$out"
  echo "round $round: $name: $peak, $ms ms" >&2
}

rm -f "$work/results"
for ((round = 1; round <= rounds; round++)); do
  run "2 GB in memory" 1 "$work/synthetic" data.train_fraction=0.25 data.cache_mb=all
  run "2 GB from disk" 1 "$work/synthetic" data.train_fraction=0.25 data.cache_mb=512
  run "8 GB from disk" 1 "$work/synthetic" data.cache_mb=512
  if drop_caches; then
    run "8 GB from disk, page cache dropped" 1 "$work/synthetic" data.cache_mb=512
  fi
  run "8 GB from disk, 2 ranks" 2 "$work/synthetic" data.cache_mb=512
  run "demo in memory" 1 "$demo" data.cache_mb=all
  run "demo from disk" 1 "$demo" data.cache_mb=512
done

# The bound itself: runs long enough to fill a 32 MB cache (100 iterations read about 60 MB of frames), at both
# sizes; the lead rank's last lines say how much the cache held.
round=bound
for data in "2 GB:data.train_fraction=0.25" "8 GB:data.train_fraction=1"; do
  iterations=100 run "${data%%:*} from disk, 32 MB cache, 100 iterations" 1 "$work/synthetic" "${data#*:}" data.cache_mb=32
done

# One row per run name, in the order first run: the largest peak RSS of the rounds, the median time of the
# rounds, and its ratio to the in-memory run of the same data ("2 GB in memory" for the synthetic set).
awk -F'|' '
  { if (!($1 in n)) { order[++runs] = $1; settings[$1] = $2; held[$1] = $5 }
    if ($4 == "") { fail[$1] = $3; next }
    t[$1, ++n[$1]] = $4; if (!($1 in peak) || total($3) > total(peak[$1])) peak[$1] = $3 }
  function total(s,   a, i, m, x) {
    m = split(s, a, " ")
    for (i = 1; i <= m; i++) if (a[i] ~ /^[0-9]+$/) x += a[i]
    return x
  }
  function median(name,   i, j, k, m, v) {
    m = n[name]
    for (i = 1; i <= m; i++) v[i] = t[name, i] + 0
    for (i = 1; i <= m; i++) for (j = i + 1; j <= m; j++) if (v[j] < v[i]) { k = v[i]; v[i] = v[j]; v[j] = k }
    return m % 2 ? v[(m + 1) / 2] : (v[m / 2] + v[m / 2 + 1]) / 2
  }
  END {
    print "| run | settings | peak RSS (per rank) | cache held at the end | ms per iteration | iterations/s | time / in memory |"
    print "|---|---|---|---|---|---|---|"
    for (r = 1; r <= runs; r++) {
      name = order[r]
      if (name in fail) { printf "| %s | %s | %s | | | | |\n", name, settings[name], fail[name]; continue }
      ref = name ~ /^demo/ ? "demo in memory" : "2 GB in memory"
      ms = median(name)
      ratio = (ref in n) ? sprintf("%.2f", ms / median(ref)) : ""
      printf "| %s | %s | %s | %s | %.0f | %.2f | %s |\n", name, settings[name], peak[name], held[name], ms, 1000 / ms,
             ratio
    }
  }' "$work/results"
