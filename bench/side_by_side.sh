#!/usr/bin/env bash
# Two runs side by side on one machine: the step of one engine alone, and of two engines
# stepping at the same time, each at THREADS threads (default: all cores, as integrator.threads
# = 0 gives), and each at one thread; grainscope_bench_step on one recorded state, medians of
# REPS repetitions of STEPS steps within each engine, ROUNDS rounds.
#
#   bench/side_by_side.sh STATE.h5 [BENCH_STEP ...]
# env: STEPS (1000) REPS (3) ROUNDS (2) THREADS (nproc)
# STATE.h5: any run file with a checkpoint (the paper's loading state: docs/performance.md).
# Several BENCH_STEP binaries (default: build/app/grainscope_bench_step) are taken in turn
# within each round, so that an old and a new engine are compared side by side.
# Prints per binary and case the ns per particle-step (wall) of each engine, and the ratio of
# the pair's mean to the engine alone (2 would be a fair share of the cores).
set -euo pipefail
HERE="$(cd "$(dirname "$0")/.." && pwd)"
[ $# -ge 1 ] || { sed -n 2,13p "$0" >&2; exit 2; }
STATE=$1; shift
[ -f "$STATE" ] || { echo "$STATE: no such file" >&2; exit 2; }
BINS=("$@"); [ ${#BINS[@]} -gt 0 ] || BINS=("$HERE/build/app/grainscope_bench_step")
for b in "${BINS[@]}"; do [ -x "$b" ] || { echo "$b: not an executable (build first)" >&2; exit 2; }; done
STEPS=${STEPS:-1000}; REPS=${REPS:-3}; ROUNDS=${ROUNDS:-2}; THREADS=${THREADS:-$(nproc)}
TMP=$(mktemp -d -t gs-side.XXXX); trap 'rm -rf "$TMP"' EXIT
echo "# $(date -u +%FT%TZ) $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'), nproc=$(nproc), loadavg=$(cut -d' ' -f1-3 /proc/loadavg)"
echo "# grainscope $(git -C "$HERE" rev-parse --short HEAD), state $STATE, STEPS=$STEPS REPS=$REPS ROUNDS=$ROUNDS THREADS=$THREADS"
ns() { grep '^median:' "$1" | awk '{print $2}'; }
for r in $(seq "$ROUNDS"); do
  for b in "${BINS[@]}"; do
    for t in "$THREADS" 1; do
      "$b" "$STATE" --steps "$STEPS" --reps "$REPS" --threads "$t" > "$TMP/alone"
      "$b" "$STATE" --steps "$STEPS" --reps "$REPS" --threads "$t" > "$TMP/one" &
      p1=$!
      "$b" "$STATE" --steps "$STEPS" --reps "$REPS" --threads "$t" > "$TMP/two" &
      p2=$!
      wait "$p1" "$p2"
      a=$(ns "$TMP/alone"); x=$(ns "$TMP/one"); y=$(ns "$TMP/two")
      echo "round $r $b threads=$t alone=$a side_by_side=($x $y) ratio=$(awk -v a="$a" -v x="$x" -v y="$y" 'BEGIN { printf "%.2f", (x + y) / 2 / a }')"
    done
  done
done
