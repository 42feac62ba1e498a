#!/usr/bin/env bash
# The console's acceptance transcript (docs/console.md): runs docs/console/acceptance.gs on
# biaxial_small through `grainscope step --echo` and writes what it printed into
# docs/console/transcript.txt, the stills into docs/console/*.png, the movie of the second run
# into runs/console-rerun-ke.mp4 and the second run's file into runs/console-rerun.h5 (neither
# belongs in git). Then it checks that the saved file resumes. About 5 minutes on one core.
#
#   docs/console/make.sh          (GRAINSCOPE overrides the binary, default build/app/grainscope)
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
gs=${GRAINSCOPE:-"$root/build/app/grainscope"}
[ -x "$gs" ] || { echo "make.sh: $gs not found: build first" >&2; exit 2; }
cd "$root"
mkdir -p runs
out=docs/console/transcript.txt
{
    echo "\$ grainscope step scenes/biaxial_small.toml --script docs/console/acceptance.gs --echo"
    "$gs" step scenes/biaxial_small.toml --script docs/console/acceptance.gs --echo 2>&1
    echo "(exit $?)"
    echo
    echo "\$ grainscope resume runs/console-rerun.h5 --until <its t + 0.2> --quiet && grainscope info runs/console-rerun.h5"
    t=$(python3 -c 'import json,sys; print(json.load(sys.stdin)["t_checkpoint"])' < <("$gs" info runs/console-rerun.h5 --json) 2>/dev/null || echo "")
    if [ -n "$t" ]; then
        "$gs" resume runs/console-rerun.h5 --until "$(python3 -c "print($t + 0.2)")" --quiet 2>&1
        echo "(exit $?)"
    fi
    "$gs" info runs/console-rerun.h5 2>&1 | head -25
    echo
    echo "\$ ffprobe runs/console-rerun-ke.mp4 (frames, size)"
    ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames,width,height \
        -of csv=p=0 runs/console-rerun-ke.mp4 2>&1 || true
} > "$out.tmp"
mv "$out.tmp" "$out"
echo "make.sh: wrote $out"
