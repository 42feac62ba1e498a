#!/usr/bin/env bash
# Renders the README's stills of one run file into docs/stills/: one 640x360 PNG per view
# (docs/stills/<view>.png) of the loading snapshot nearest to the maximum of M_s, and a zoomed
# map of the sliding contacts there (docs/stills/sliding-zoom.png: the middle of the packing).
# The HUD and the legend sit beside the packing (render/README.md, "Layout"): every still has
# both.
#
#   docs/stills/make.sh [RUN.h5]        (default runs/biaxial_small.h5)
#
# Run from anywhere; GRAINSCOPE overrides the binary (default build/app/grainscope). The run
# must have snapshots in its loading (output.snapshot_interval); the nearest one is drawn.
# Images are written only once every one of them has been drawn.
set -euo pipefail

me=$(basename "$0")
die() {
    echo "$me: $*" >&2
    exit 2
}

root=$(cd "$(dirname "$0")/../.." && pwd)
run=${1:-"$root/runs/biaxial_small.h5"}
gs=${GRAINSCOPE:-"$root/build/app/grainscope"}
out="$root/docs/stills"
size=640x360
views=(ke ke-hot velocity sliding boxes forces status rotation displacement)

[ $# -le 1 ] || die "usage: $0 [RUN.h5]"
[ -x "$gs" ] || die "$gs not found or not executable: build first (cmake -S . -B build && cmake --build build -j2) or set GRAINSCOPE"
[ -f "$run" ] || die "$run not found: record it first ($gs run scenes/biaxial_small.toml)"
command -v python3 >/dev/null || die "python3 is needed to read \`grainscope info --json\`"

info=$("$gs" info "$run" --json) || die "grainscope info $run failed (see above)"

# One number of info's JSON; empty when the key is missing or null.
field() {
    python3 -c 'import json, sys
v = json.load(sys.stdin).get(sys.argv[1])
print("" if v is None else repr(float(v)))' "$1" <<<"$info" || die "cannot read $1 from \`grainscope info --json $run\`"
}

load=$(field sliding_max_f_over_f0)
[ -n "$load" ] || die "$run has no maximum of M_s (is it a biaxial run that reached its loading?)"
lx=$(field lx0)
ly=$(field ly0)
if [ -z "$lx" ] || [ -z "$ly" ]; then
    die "$run has no box size at the start of loading (lx0, ly0)"
fi

# The zoom: a 16:9 window (the image's aspect) 40 % of the box wide, centred on the box
# (the left and bottom walls stay at 0 during the loading).
zoom=$(python3 -c 'import sys
lx, ly = float(sys.argv[1]), float(sys.argv[2])
w = 0.4 * lx; h = w * 9 / 16
print(f"{lx/2 - w/2:.6g},{ly/2 - h/2:.6g},{lx/2 + w/2:.6g},{ly/2 + h/2:.6g}")' "$lx" "$ly")

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

echo "$me: $run at f/f0 = $load (maximum of M_s), $size, into $out/"
for view in "${views[@]}"; do
    "$gs" render "$run" --view "$view" --load "$load" --size "$size" -o "$tmp/$view.png" ||
        die "rendering view $view of $run failed (see above)"
done
"$gs" render "$run" --view sliding --load "$load" --size "$size" --zoom "$zoom" --no-hud -o "$tmp/sliding-zoom.png" ||
    die "rendering the zoomed sliding view ($zoom) of $run failed (see above)"

mkdir -p "$out"
for png in "$tmp"/*.png; do
    mv -f "$png" "$out/"
done
echo "$me: wrote ${#views[@]} views and sliding-zoom.png"
