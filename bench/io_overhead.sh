#!/usr/bin/env bash
# What the run file costs: wall time of whole runs with two grainscope builds side by side
# (e.g. before and after a change to the recorder or the HDF5 layer), interleaved, and the
# time of one checkpoint write at N = 16384.
#
#   bench/io_overhead.sh OLD_BINARY [NEW_BINARY]     NEW defaults to build/app/grainscope
# env: REPS (5), WORK (scratch dir, created if missing)
# Prints the median wall time of each build per workload and the ratio new/old.
set -euo pipefail
HERE="$(cd "$(dirname "$0")/.." && pwd)"
OLD=${1:?usage: bench/io_overhead.sh OLD_BINARY [NEW_BINARY]}
NEW=${2:-$HERE/build/app/grainscope}
REPS=${REPS:-5}
WORK=${WORK:-$(mktemp -d -t grainscope-io.XXXX)}
mkdir -p "$WORK"
median() { sort -g | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
now() { date +%s.%N; }
echo "# $(date -u +%FT%TZ) $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'), nproc=$(nproc), loadavg=$(cut -d' ' -f1-3 /proc/loadavg)"
echo "# old $OLD, new $NEW, REPS=$REPS"

# name | scene and options. biaxial_tiny writes a row every 0.01 (about 770 rows/s: the
# worst case for the file); biaxial_small to t = 12 is preparation with the paper's cadence;
# biaxial_paper to t = 0.02 with checkpoints every 0.5 s is dominated by checkpoint writes of
# 16384 disks.
WORKLOADS=(
  "tiny|$HERE/scenes/biaxial_tiny.toml"
  "small|$HERE/scenes/biaxial_small.toml --until 12"
  "paper_ckpt|$HERE/scenes/biaxial_paper.toml --until 0.02 --checkpoint-every 0.5"
)
for w in "${WORKLOADS[@]}"; do
  name=${w%%|*}; args=${w#*|}
  : > "$WORK/$name.old"; : > "$WORK/$name.new"
  for r in $(seq "$REPS"); do
    for which in old new; do
      bin=$OLD; [ $which = new ] && bin=$NEW
      t0=$(now)
      # shellcheck disable=SC2086
      "$bin" run $args -o "$WORK/$name.$which.h5" --force --quiet
      echo "$(now) - $t0" | bc >> "$WORK/$name.$which"
    done
  done
  o=$(median < "$WORK/$name.old"); n=$(median < "$WORK/$name.new")
  printf "%-11s old %8.3f s   new %8.3f s   new/old %.3f   (file %s -> %s bytes)\n" "$name" "$o" "$n" \
    "$(echo "$n / $o" | bc -l)" "$(stat -c %s "$WORK/$name.old.h5")" "$(stat -c %s "$WORK/$name.new.h5")"
done
