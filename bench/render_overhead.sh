#!/usr/bin/env bash
# What filming costs the engine: biaxial_paper (N = 16384) to t = T with filming off and on,
# interleaved. "film" is the cadence of a 900-frame movie of the paper's loading (77 time
# units / 900 = one 1280x720 ke frame with the HUD every 0.0856); "dense" films ten times as
# often, so that the cost of one frame stands out of the noise:
#   per-frame cost on the engine = (t_dense - t_off) / frames_dense
#   slowdown of the 900-frame film = 900 * per-frame cost / (wall time of the loading)
#
#   bench/render_overhead.sh [BINARY]        BINARY defaults to build/app/grainscope
# env: REPS (3), T (0.3), WORK (scratch dir, created if missing)
set -euo pipefail
HERE="$(cd "$(dirname "$0")/.." && pwd)"
BIN=${1:-$HERE/build/app/grainscope}
REPS=${REPS:-3}
T=${T:-0.3}
WORK=${WORK:-$(mktemp -d -t grainscope-film.XXXX)}
mkdir -p "$WORK"
median() { sort -g | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
now() { date +%s.%N; }
echo "# $(date -u +%FT%TZ) $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'), nproc=$(nproc), loadavg=$(cut -d' ' -f1-3 /proc/loadavg)"
echo "# $BIN, biaxial_paper to t = $T, REPS=$REPS"
FILM=(--set 'render.views=["ke"]' --set render.on='"always"' --set render.size='"1280x720"' --set render.hud=true)
: > "$WORK/off"; : > "$WORK/film"; : > "$WORK/dense"
for r in $(seq "$REPS"); do
  for which in off film dense; do
    t0=$(now)
    case $which in
      off) "$BIN" run "$HERE/scenes/biaxial_paper.toml" -o "$WORK/off.h5" --force --quiet --until "$T" ;;
      film) "$BIN" run "$HERE/scenes/biaxial_paper.toml" -o "$WORK/film.h5" --force --quiet --until "$T" \
              "${FILM[@]}" --set render.interval=0.0856 ;;
      dense) "$BIN" run "$HERE/scenes/biaxial_paper.toml" -o "$WORK/dense.h5" --force --quiet --until "$T" \
               "${FILM[@]}" --set render.interval=0.00856 ;;
    esac
    echo "$(now) - $t0" | bc >> "$WORK/$which"
  done
done
frames() { ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames -of csv=p=0 "$1"; }
nf=$(frames "$WORK/film-ke.mp4"); nd=$(frames "$WORK/dense-ke.mp4")
o=$(median < "$WORK/off"); f=$(median < "$WORK/film"); d=$(median < "$WORK/dense")
printf "off   %8.2f s\nfilm  %8.2f s (%d frames)   film/off  %.4f\ndense %8.2f s (%d frames)   dense/off %.4f\n" \
  "$o" "$f" "$nf" "$(echo "$f / $o" | bc -l)" "$d" "$nd" "$(echo "$d / $o" | bc -l)"
per=$(echo "($d - $o) / $nd" | bc -l)
printf "engine time per frame: %.4f s; wall time per unit of simulated time: %.1f s\n" "$per" "$(echo "$o / $T" | bc -l)"
printf "900-frame film of the paper's loading (77 time units): slowdown %.2f %%\n" \
  "$(echo "100 * 900 * $per / (77 * $o / $T)" | bc -l)"
