#!/usr/bin/env bash
# The workbench's input-to-frame latency at N = 16384 (bench/workbench_latency.py): makes a run file
# of scenes/biaxial_paper.toml stopped at t = 0.05 (the disks of the paper's size; a few seconds),
# then measures; with a third argument, a finished run file (biaxial_small run to its end: ~20000
# rows, 537 snapshots, the case where every command once re-read the whole /series), also on it,
# at its end and after `goto t=60`. The load average (and what used the CPU) is printed before each.
# Usage: bench/workbench_latency.sh [BUILD_DIR] [TRIES] [FINISHED.h5] > bench/results/DATE-workbench-latency.txt
set -euo pipefail
cd "$(dirname "$0")/.."
B=${1:-build}
T=${2:-15}
FINISHED=${3:-}
RUN=$(mktemp -d)/paper.h5
"$B/app/grainscope" run scenes/biaxial_paper.toml --until 0.05 -o "$RUN" --force --quiet
machine() {
  echo "machine: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg), $(date -u +%FT%TZ), commit $(git rev-parse --short HEAD)"
  echo "busiest processes now: $(top -b -n 1 -w 512 -o %CPU | sed -n '8,11p' | awk '{printf "%s %s%%; ", $12, $9}')"
}
machine
/usr/bin/python3 bench/workbench_latency.py --grainscope "$B/app/grainscope" --target "$RUN" --tries "$T"
rm -rf "$(dirname "$RUN")"
if [ -n "$FINISHED" ]; then
  echo; machine
  /usr/bin/python3 bench/workbench_latency.py --grainscope "$B/app/grainscope" --target "$FINISHED" --tries "$T"
  echo; machine
  /usr/bin/python3 bench/workbench_latency.py --grainscope "$B/app/grainscope" --target "$FINISHED" --tries "$T" \
    --before "goto t=60"
fi
