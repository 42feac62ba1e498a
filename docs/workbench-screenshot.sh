#!/usr/bin/env bash
# Makes docs/workbench.png: biaxial_small (FIRE preparation, to its end; ~5 min) opened by the
# workbench with a larger stop strain (so that Play goes on), driven in headless Chromium by the
# browser test (play, pause, a zoom, a click), then the zoom undone, `goto t=55` (near the maximum
# of M_s) and a click on the disk at the centre; the screenshot reduced to 1200 px and 128 colours
# by ffmpeg. With --finished, docs/workbench-finished.png instead: the same run opened as it is,
# finished (Play replays its snapshots), then `goto t=55`, Play (the replay) until t = 60, Pause
# and the click. Usage: docs/workbench-screenshot.sh [BUILD_DIR] [--finished]
set -euo pipefail
cd "$(dirname "$0")/.."
B=${1:-build}
MODE=${2:-}
W=$(mktemp -d)
"$B/app/grainscope" run scenes/biaxial_small.toml -o "$W/biaxial_small.h5" --force --quiet \
  --set 'render.views=[]' --set 'prepare.method="fire"'
if [ "$MODE" = "--finished" ]; then
  OUT=docs/workbench-finished.png
  /usr/bin/python3 tests/test_workbench_browser.py --grainscope "$B/app/grainscope" --source . \
    --target "$W/biaxial_small.h5" --screenshot "$W/shot.png" --screenshot-at "goto t=55" --replay-to 60
else
  OUT=docs/workbench.png
  /usr/bin/python3 tests/test_workbench_browser.py --grainscope "$B/app/grainscope" --source . \
    --target "$W/biaxial_small.h5" --set load.stop_strain=0.3 --screenshot "$W/shot.png" --screenshot-at "goto t=55"
fi
ffmpeg -loglevel error -y -i "$W/shot.png" \
  -vf "scale=1200:-1:flags=lanczos,split[a][b];[a]palettegen=max_colors=128[p];[b][p]paletteuse=dither=none" \
  "$OUT"
rm -rf "$W"
ls -l "$OUT"
