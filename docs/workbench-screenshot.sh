#!/usr/bin/env bash
# Makes docs/workbench.png: biaxial_small (FIRE preparation, to its end; ~5 min) opened by the
# workbench with a larger stop strain (so that Play goes on), driven in headless Chromium by the
# browser test (play, pause, a zoom, a click), then the zoom undone, `goto t=55` (near the maximum
# of M_s) and a click on the disk at the centre; the screenshot reduced to 1200 px and 128 colours
# by ffmpeg. Usage: docs/workbench-screenshot.sh [BUILD_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
B=${1:-build}
W=$(mktemp -d)
"$B/app/grainscope" run scenes/biaxial_small.toml -o "$W/biaxial_small.h5" --force --quiet \
  --set 'render.views=[]' --set 'prepare.method="fire"'
/usr/bin/python3 tests/test_workbench_browser.py --grainscope "$B/app/grainscope" --source . \
  --target "$W/biaxial_small.h5" --set load.stop_strain=0.3 --screenshot "$W/shot.png" --screenshot-at "goto t=55"
ffmpeg -loglevel error -y -i "$W/shot.png" \
  -vf "scale=1200:-1:flags=lanczos,split[a][b];[a]palettegen=max_colors=128[p];[b][p]paletteuse=dither=none" \
  docs/workbench.png
rm -rf "$W"
ls -l docs/workbench.png
