#!/usr/bin/env bash
# What catching the event states costs (events.states, engine/event_states.h): biaxial_small
# (1 thread) is run once to t = FROM (default 85, the loading, before its first precursor),
# then resumed to t = TO (default 106: the loading with its first two precursors) from copies
# of that file REPS times (default 3) with events.states = true and false interleaved. Prints
# each segment's wall seconds, the medians and the ratio on/off.
#
#   bench/event_states_cost.sh [BUILD]      (BUILD default: build)
set -euo pipefail
HERE="$(cd "$(dirname "$0")/.." && pwd)"
GS="${1:-$HERE/build}/app/grainscope"
FROM=${FROM:-85} TO=${TO:-106} REPS=${REPS:-3}
[ -x "$GS" ] || { echo "build first: cmake -S . -B build && cmake --build build -j2" >&2; exit 2; }
DIR=$(mktemp -d /tmp/gs-event-states-XXXX)
trap 'rm -rf "$DIR"' EXIT
"$GS" run "$HERE/scenes/biaxial_small.toml" -o "$DIR/base.h5" -q --until "$FROM" \
    --set integrator.threads=1 --set 'render.views=[]'
seconds() { # the wall seconds of the file's last segment: wall_seconds after minus before
    "$GS" info "$1" --json | sed -n 's/^  "wall_seconds": \([0-9.e+-]*\),$/\1/p'
}
base=$(seconds "$DIR/base.h5")
on=() off=()
for r in $(seq "$REPS"); do
  for mode in true false; do
    cp "$DIR/base.h5" "$DIR/$mode.h5"
    "$GS" resume "$DIR/$mode.h5" -q --until "$TO" --set events.states=$mode
    s=$(echo "$(seconds "$DIR/$mode.h5") - $base" | bc -l)
    printf 'rep %d states=%-5s %.2f s  (%s)\n' "$r" "$mode" "$s" \
      "$("$GS" events "$DIR/$mode.h5" --dry-run 2>/dev/null | head -1 | cut -c1-60)"
    if [ "$mode" = true ]; then on+=("$s"); else off+=("$s"); fi
  done
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }
m_on=$(median "${on[@]}") m_off=$(median "${off[@]}")
printf 'median: states on %.2f s, off %.2f s, on/off %.4f (t = %s .. %s, %d reps, N = 1024, 1 thread)\n' \
  "$m_on" "$m_off" "$(echo "$m_on / $m_off" | bc -l)" "$FROM" "$TO" "$REPS"
