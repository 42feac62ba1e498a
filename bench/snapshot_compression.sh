#!/usr/bin/env bash
# What compressing the snapshots saves and costs (h5::Storage::Compressed: shuffle + deflate,
# app/runfile/h5.h). OLD is a grainscope that writes them plain, NEW one that compresses them.
#   1. Whole runs of biaxial_small (1 thread, no film) with OLD and NEW interleaved, REPS times
#      (default 3): wall and CPU seconds (user + system: what a shared machine's other load
#      disturbs least) of each, the medians and the ratios new/old; the files' sizes by part
#      (NEW's `info`, which reads either file).
#   2. One snapshot's write and commit in the recorder's path, plain and compressed
#      (grainscope_bench_snapshot_write on NEW's file: ROUNDS rounds, default 3).
#   3. The candidate filter pipelines on the same snapshots (bench/snapshot_filters.py, h5py).
#
#   bench/snapshot_compression.sh OLD_BINARY [NEW_BUILD]      (NEW_BUILD default: build)
# env: REPS (3), ROUNDS (3), UNTIL (a run time to stop at; default: the whole run)
set -euo pipefail
HERE="$(cd "$(dirname "$0")/.." && pwd)"
OLD=${1:?usage: bench/snapshot_compression.sh OLD_BINARY [NEW_BUILD]}
BUILD=${2:-$HERE/build}
NEW=$BUILD/app/grainscope
WRITE=$BUILD/app/grainscope_bench_snapshot_write
REPS=${REPS:-3} ROUNDS=${ROUNDS:-3}
for b in "$OLD" "$NEW" "$WRITE"; do [ -x "$b" ] || { echo "$b: not an executable (build first)" >&2; exit 2; }; done
DIR=$(mktemp -d /tmp/gs-snapshot-compression-XXXX)
trap 'rm -rf "$DIR"' EXIT
ARGS=(--set integrator.threads=1 --set 'render.views=[]')
[ -n "${UNTIL:-}" ] && ARGS+=(--until "$UNTIL")
echo "# $(date -u +%FT%TZ) $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'), nproc=$(nproc), loadavg=$(cut -d' ' -f1-3 /proc/loadavg)"
echo "# old $OLD, new $NEW (commit $(git -C "$HERE" rev-parse --short HEAD)), REPS=$REPS, biaxial_small ${UNTIL:+to t = $UNTIL}"
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }
old=() new=() cpu_old=() cpu_new=()
for r in $(seq "$REPS"); do
  for which in old new; do
    bin=$OLD; [ $which = new ] && bin=$NEW
    /usr/bin/time -f '%e %U %S' -o "$DIR/time" \
      "$bin" run "$HERE/scenes/biaxial_small.toml" -o "$DIR/$which.h5" --force --quiet "${ARGS[@]}"
    read -r wall user sys < "$DIR/time"
    cpu=$(echo "$user + $sys" | bc -l)
    printf 'rep %d %-3s wall %7.2f s  cpu %7.2f s  file %s bytes  (loadavg %s)\n' "$r" "$which" "$wall" "$cpu" \
      "$(stat -c %s "$DIR/$which.h5")" "$(cut -d' ' -f1 /proc/loadavg)"
    if [ $which = old ]; then old+=("$wall") cpu_old+=("$cpu"); else new+=("$wall") cpu_new+=("$cpu"); fi
  done
done
m_old=$(median "${old[@]}") m_new=$(median "${new[@]}")
c_old=$(median "${cpu_old[@]}") c_new=$(median "${cpu_new[@]}")
printf 'median wall: old %.2f s, new %.2f s, new/old %.4f\n' "$m_old" "$m_new" "$(echo "$m_new / $m_old" | bc -l)"
printf 'median cpu:  old %.2f s, new %.2f s, new/old %.4f\n' "$c_old" "$c_new" "$(echo "$c_new / $c_old" | bc -l)"
for which in old new; do
  echo "## $which file (sizes by grainscope info of new):"
  "$NEW" info "$DIR/$which.h5" | sed -n '/^  sizes/,/^    file /p'
done
echo "## one snapshot's write + commit (grainscope_bench_snapshot_write, new file's snapshots)"
"$WRITE" "$DIR/new.h5" --rounds "$ROUNDS" --dir "$DIR"
if /usr/bin/python3 -c 'import h5py' 2>/dev/null; then
  echo "## filter pipelines (bench/snapshot_filters.py, h5py)"
  (cd "$DIR" && /usr/bin/python3 "$HERE/bench/snapshot_filters.py" "$DIR/new.h5")
fi
