#!/usr/bin/env bash
# What the paper's analyses cost a default run: whole runs of an OLD build (before the analyses)
# against this build, interleaved, with everything on (the default: every series column,
# precursor trigger, no filming) and with only the old columns and the trigger off
# (output.series = the 30 columns of before, events.precursors = false).
#
#   bench/observables_speed.sh OLD_BINARY [NEW_BINARY]     NEW defaults to build/app/grainscope
# env: REPS (3), WORK (scratch dir, created if missing)
# Prints medians and the ratios new/old.
set -euo pipefail
HERE="$(cd "$(dirname "$0")/.." && pwd)"
OLD=${1:?usage: bench/observables_speed.sh OLD_BINARY [NEW_BINARY]}
NEW=${2:-$HERE/build/app/grainscope}
REPS=${REPS:-3}
WORK=${WORK:-$(mktemp -d -t grainscope-obs.XXXX)}
mkdir -p "$WORK"
median() { sort -g | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
now() { date +%s.%N; }
echo "# $(date -u +%FT%TZ) $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'), nproc=$(nproc), loadavg=$(cut -d' ' -f1-3 /proc/loadavg)"
echo "# old $OLD, new $NEW, REPS=$REPS"
OLDCOLS='["t","step","phase","t_load","f_x","f_y","f_over_f0","lx","ly","volume","strain","stress","ekin","ekin_walls","e_elastic","work","contacts","sliding","fn_mean","fn_sliding_mean","fw_left","fw_right","fw_bottom","fw_top","cs","sc","so","co","os","oc"]'
# biaxial_tiny: 256 disks, half of it loading (rows every 0.01); biaxial_small to t = 55:
# preparation and 5 time units of loading at N = 1024. Filming off in both.
# The old build does not know [render]: the scenes without it.
for sc in biaxial_tiny biaxial_small; do
  sed '/^# The movie of the loading/,$d; /^\[render\]/,$d' "$HERE/scenes/$sc.toml" > "$WORK/$sc.toml"
done
WORKLOADS=(
  "tiny|$WORK/biaxial_tiny.toml"
  "small55|$WORK/biaxial_small.toml --until 55"
)
for w in "${WORKLOADS[@]}"; do
  name=${w%%|*}; args=${w#*|}
  : > "$WORK/$name.old"; : > "$WORK/$name.all"; : > "$WORK/$name.lean"
  for r in $(seq "$REPS"); do
    for which in old all lean; do
      t0=$(now)
      case $which in
        # shellcheck disable=SC2086
        old) "$OLD" run $args -o "$WORK/$name.old.h5" --force --quiet ;;
        # shellcheck disable=SC2086
        all) "$NEW" run $args -o "$WORK/$name.all.h5" --force --quiet ;;
        # shellcheck disable=SC2086
        lean) "$NEW" run $args -o "$WORK/$name.lean.h5" --force --quiet \
                --set "output.series=$OLDCOLS" --set events.precursors=false ;;
      esac
      echo "$(now) - $t0" | bc >> "$WORK/$name.$which"
    done
  done
  o=$(median < "$WORK/$name.old"); a=$(median < "$WORK/$name.all"); l=$(median < "$WORK/$name.lean")
  printf "%-8s old %8.2f s   new, all columns + trigger %8.2f s (%.3f)   new, old columns, no trigger %8.2f s (%.3f)\n" \
    "$name" "$o" "$a" "$(echo "$a / $o" | bc -l)" "$l" "$(echo "$l / $o" | bc -l)"
done
