#!/usr/bin/env bash
# Regenerates docs/ensembles/: the study of docs/ensembles/ensemble.toml (56 cases, 2.1 CPU-hours:
# 75 minutes on two cores here; README.md has the measured times), then its tables and figures.
# A killed study goes on where it stopped when this script is run again.
#   docs/ensembles/make.sh [DIR]      (DIR: where the cases' run files go, default runs/ensemble)
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-runs/ensemble}
gs=${GRAINSCOPE:-build/app/grainscope}
"$gs" study docs/ensembles/ensemble.toml -o "$out"
cp "$out/study.h5" "$out/study.csv" "$out/study.md" "$out/events.csv" docs/ensembles/
for f in ensemble-failure ensemble-spread ensemble-sliding_max_per_disk ensemble-precursors_before_failure \
         ensemble-first_precursor_f_over_f0 ensemble-cpu_seconds; do
    "$gs" plot "$out/study.h5" --figure "$f" -o "docs/ensembles/$f.png" --force
done
