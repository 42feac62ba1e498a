#!/usr/bin/env bash
# The console's acceptance transcript (docs/console.md): runs docs/console/acceptance.gs on
# biaxial_small through `grainscope step --echo` and writes what it printed into
# docs/console/transcript.txt, the stills into docs/console/*.png, the movie of the second run
# into runs/console-rerun-movie.mp4, the run file at the mark into runs/console-before.h5 and the
# second run's into runs/console-rerun.h5 (none of these belongs in git). Then it checks that the
# saved file resumes (without the scene's own filming, which would write
# runs/console-rerun-ke.mp4) and counts the movie's frames. About 6 minutes on one core.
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
    echo "\$ grainscope resume runs/console-rerun.h5 --until <its t + 0.2> --set render.views=[] --quiet && grainscope info runs/console-rerun.h5"
    t=$(python3 -c 'import json,sys; print(json.load(sys.stdin)["t_checkpoint"])' < <("$gs" info runs/console-rerun.h5 --json) 2>/dev/null || echo "")
    if [ -n "$t" ]; then
        "$gs" resume runs/console-rerun.h5 --until "$(python3 -c "print($t + 0.2)")" --set render.views=[] --quiet 2>&1
        echo "(exit $?)"
    fi
    "$gs" info runs/console-rerun.h5 2>&1 | head -25
    echo
    # Which of the two changes brings the second run's early precursors: from the mark saved as
    # runs/console-before.h5, unchanged (a bit-identical continuation: the first run's precursor
    # again), with dt halved only, with denser output only (the same trajectory).
    for setup in "" "set integrator.steps_per_contact 100" \
                 "set output.sample_interval 0.001\nset output.dense_interval 0.0001"; do
        echo
        echo "\$ printf '${setup}\nuntil precursor\n' | grainscope step runs/console-before.h5 --echo"
        printf "${setup}\nuntil precursor\n" | "$gs" step runs/console-before.h5 --echo 2>&1
    done
    echo
    echo "\$ ffprobe runs/console-rerun-movie.mp4 (width, height, frames)"
    ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=width,height,nb_read_frames \
        -of csv=p=0 runs/console-rerun-movie.mp4 2>&1 || true
} > runs/console-transcript.tmp
mv runs/console-transcript.tmp "$out"
echo "make.sh: wrote $out"
