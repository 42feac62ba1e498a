#!/bin/sh
# The table of stability limits (docs/stability.md): for every scheme the scene reader
# accepts, the steps_per_contact below which each case fails (bench/stability_limits.cpp).
#   bench/stability_limits.sh [BUILD_DIR] > bench/results/$(hostname)-stability.md
set -eu
B=${1:-build}
G=$B/app/grainscope
# The schemes: the scene reader's own list, from its message for a name it does not know.
schemes=$($G run scenes/pair_oblique.toml -o /tmp/stability-probe-$$.h5 --quiet \
            --set integrator.scheme=not-a-scheme 2>&1 | sed -n 's/.*expected one of //p' | tr -d '",' ) || true
[ -n "$schemes" ] || { echo "could not read the schemes from the scene reader" >&2; exit 2; }
args=""
for s in $schemes; do args="$args --scheme $s"; done
echo "# stability limits, $(date -u +%Y-%m-%dT%H:%MZ), commit $(git rev-parse --short HEAD), $(uname -n), schemes: $schemes"
echo
exec "$B/app/grainscope_bench_stability" $args
