#!/usr/bin/env bash
# The workbench's input-to-frame latency at N = 16384 (bench/workbench_latency.py): makes a run file
# of scenes/biaxial_paper.toml stopped at t = 0.05 (the disks of the paper's size; a few seconds),
# then measures. Usage: bench/workbench_latency.sh [BUILD_DIR] [TRIES] > bench/results/DATE-workbench-latency.txt
set -euo pipefail
cd "$(dirname "$0")/.."
B=${1:-build}
T=${2:-15}
RUN=$(mktemp -d)/paper.h5
"$B/app/grainscope" run scenes/biaxial_paper.toml --until 0.05 -o "$RUN" --force --quiet
echo "machine: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg), $(date -u +%F)"
/usr/bin/python3 bench/workbench_latency.py --grainscope "$B/app/grainscope" --target "$RUN" --tries "$T"
rm -rf "$(dirname "$RUN")"
