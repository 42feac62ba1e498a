#!/bin/sh
# The long run of docs/stability.md: an elastic frictionless gas of 12 disks in a periodic
# box for 1e8 steps (CI runs the same test for 1e6 steps, tests/test_extremes.cpp), printing
# the energy error at the end, its worst over the run and the momentum drift.
#   bench/stability_longrun.sh [BUILD_DIR] [STEPS]
set -eu
B=${1:-build}
STEPS=${2:-100000000}
echo "# long elastic run, $STEPS steps, $(date -u +%Y-%m-%dT%H:%MZ), commit $(git rev-parse --short HEAD), $(uname -n)"
start=$(date +%s)
GRAINSCOPE_LONG_STEPS=$STEPS "$B/tests/grainscope_tests" --gtest_filter=Extremes.ALongElasticRunKeepsItsEnergyAndMomentum |
    grep -E "^steps|OK|FAILED"
echo "wall time $(( $(date +%s) - start )) s"
