#!/usr/bin/env bash
# Re-makes docs/reproduction/ (the report of the paper's own system, N = 16384) from a run of
# scenes/biaxial_paper.toml:
#
#   grainscope run scenes/biaxial_paper.toml -o runs/paper.h5 --set integrator.threads=2   # ~70 min on 2 cores
#   docs/reproduction/make.sh runs/paper.h5
#
# It replaces the report in docs/reproduction/ (grainscope report --force) and writes beside it
# info.json (the run's `grainscope info --json`). GRAINSCOPE overrides the binary (default
# build/app/grainscope). docs/reproduction.md says what the report shows and why it differs.
set -euo pipefail
me=$(basename "$0")
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
gs=${GRAINSCOPE:-$root/build/app/grainscope}
run=${1:-$root/runs/paper.h5}
[ -x "$gs" ] || { echo "$me: no grainscope at $gs (build it, or set GRAINSCOPE)" >&2; exit 2; }
[ -f "$run" ] || { echo "$me: no run file $run (see the top of this script)" >&2; exit 2; }
scene=$("$gs" info "$run" --json | python3 -c 'import json,sys; print(json.load(sys.stdin)["scene"])')
[ "$scene" = biaxial_paper ] || { echo "$me: $run is a run of $scene, not of biaxial_paper" >&2; exit 2; }
"$gs" report "$run" -o "$here" --force
"$gs" info "$run" --json > "$here/info.json"
echo "$me: $(ls "$here" | wc -l) files, $(du -sh "$here" | cut -f1) in $here"
