#!/usr/bin/env bash
# Regenerates docs/ensembles/: the study of docs/ensembles/ensemble.toml (56 cases, 2.1 CPU-hours:
# 75 minutes on two cores here; README.md has the measured times), its tables and figures, the
# precursor rule's sweep over its run files (rule_sweep.py), then the rate study of
# docs/ensembles/rates/rates.toml (40 cases, about 35 minutes here) and its figures.
# A killed study goes on where it stopped when this script is run again.
#   docs/ensembles/make.sh [DIR [RATES_DIR]]   (where the cases' run files go; default
#                                               runs/ensemble and runs/rates)
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-runs/ensemble}
rates=${2:-runs/rates}
gs=${GRAINSCOPE:-build/app/grainscope}
"$gs" study docs/ensembles/ensemble.toml -o "$out"
cp "$out/study.h5" "$out/study.csv" "$out/study.md" "$out/events.csv" docs/ensembles/
for f in ensemble-failure ensemble-spread ensemble-sliding_max_per_disk ensemble-precursors_before_failure \
         ensemble-first_precursor_f_over_f0 ensemble-cpu_seconds; do
    "$gs" plot "$out/study.h5" --figure "$f" -o "docs/ensembles/$f.png" --force
done
GRAINSCOPE="$gs" python3 docs/ensembles/rule_sweep.py "$out" docs/ensembles/rule.csv

"$gs" study docs/ensembles/rates/rates.toml -o "$rates"
cp "$rates/study.h5" "$rates/study.csv" "$rates/study.md" "$rates/events.csv" docs/ensembles/rates/
for f in ensemble-failure ensemble-sliding_max_per_disk ensemble-sliding_max_f_over_f0 \
         ensemble-precursors_before_failure ensemble-first_precursor_f_over_f0 ensemble-cpu_seconds; do
    "$gs" plot "$rates/study.h5" --figure "$f" -o "docs/ensembles/rates/$f.png" --force
done
