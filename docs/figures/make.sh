#!/bin/sh
# Renders the paper's figures of one run file into docs/figures/ (640x480 PNG), with the data
# of each beside it (NAME.dat), and the close-up of the first precursor when the run has one.
#
#   docs/figures/make.sh [RUN.h5]        (default runs/biaxial_small.h5)
#
# Run from anywhere; GRAINSCOPE overrides the binary (default build/app/grainscope).
set -eu

root=$(cd "$(dirname "$0")/../.." && pwd)
run=${1:-"$root/runs/biaxial_small.h5"}
gs=${GRAINSCOPE:-"$root/build/app/grainscope"}
out="$root/docs/figures"
size=640x480

if [ ! -x "$gs" ]; then
    echo "make.sh: $gs not found: build first (cmake -S . -B build && cmake --build build -j2)" >&2
    exit 2
fi
if [ ! -f "$run" ]; then
    echo "make.sh: $run not found: record it first (build/app/grainscope run scenes/biaxial_small.toml)" >&2
    exit 2
fi

failed=0
for figure in stress-strain kinetic-energy volume-contacts power sliding normal-forces transitions ttest; do
    if ! "$gs" plot "$run" --figure "$figure" -o "$out/$figure.png" --data "$out/$figure.dat" --size "$size" --force; then
        echo "make.sh: $figure failed" >&2
        failed=1
    fi
done

# The first precursor, when /events/precursors has a row (`export` says how many rows).
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
if "$gs" export "$run" --csv "$tmp" >/dev/null && [ -f "$tmp/precursors.csv" ] &&
    [ "$(wc -l <"$tmp/precursors.csv")" -gt 1 ]; then
    "$gs" plot "$run" --figure precursor --event 0 -o "$out/precursor-0.png" --data "$out/precursor-0.dat" --force \
        --size 640x720 || failed=1
    # At N = 1024 the noise of M_s (about sqrt(M_s)) alone can reach the paper's 10 % drop: also
    # the first event whose drop is at least 20 %, the kind the paper's figures show.
    big=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "drop_fraction") c = i; next }
                   c && $c >= 0.2 { print NR - 2; exit }' "$tmp/precursors.csv")
    if [ -n "$big" ]; then
        "$gs" plot "$run" --figure precursor --event "$big" -o "$out/precursor-large.png" \
            --data "$out/precursor-large.dat" --size 640x720 --force || failed=1
    fi
else
    echo "make.sh: $run has no precursor events: no close-up"
fi
exit $failed
