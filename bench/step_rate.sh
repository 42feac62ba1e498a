#!/usr/bin/env bash
# Step rate of grainscope on a prepared, jammed frictional packing under the biaxial load,
# and (optionally) of LAMMPS on the peer workload in ../shared/peers/lammps, side by side.
#
#   bench/step_rate.sh [N ...]          default N = 1024 16384
# env: REPS (5) SPAN (simulated loading time per repetition, 0.05) WORK (scratch dir)
#      LAMMPS=1 also times LAMMPS 1-rank (pair granular and gran/hooke/history) on the peer
#      packing (16384 disks), interleaved with grainscope, NSTEPS_LMP (5000) steps each.
# Prints medians of REPS and the ratios.
set -euo pipefail
HERE="$(cd "$(dirname "$0")/.." && pwd)"
GS="$HERE/build/app/grainscope"
REPS=${REPS:-5}; SPAN=${SPAN:-0.05}; NSTEPS_LMP=${NSTEPS_LMP:-5000}
WORK=${WORK:-$(mktemp -d -t grainscope-bench.XXXX)}
mkdir -p "$WORK"
SIZES=("$@"); [ ${#SIZES[@]} -gt 0 ] || SIZES=(1024 16384)
[ -x "$GS" ] || { echo "build first: cmake -S . -B build && cmake --build build -j2" >&2; exit 2; }
median() { sort -g | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
echo "# $(date -u +%FT%TZ) $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'), nproc=$(nproc), loadavg=$(cut -d' ' -f1-3 /proc/loadavg)"
echo "# grainscope $(git -C "$HERE" rev-parse --short HEAD), REPS=$REPS, SPAN=$SPAN"

# 1. Prepare one packing per size (biaxial_small.toml with packing.n = N: radii from the paper's
#    mass-and-size rule, so N = 16384 has the paper's radii): the paper's protocol with a short, strongly damped preparation,
#    stopped just after loading starts (friction on, springs loading).
declare -A PREP T0
for n in "${SIZES[@]}"; do
  PREP[$n]="$WORK/prep_$n.h5"
  T0[$n]=3.02
  if [ ! -f "${PREP[$n]}" ]; then
    echo "# preparing N=$n ..." >&2
    "$GS" run "$HERE/scenes/biaxial_small.toml" -o "${PREP[$n]}" --force --quiet --until "${T0[$n]}" \
      --set packing.n="$n" \
      --set prepare.global_damping_time=1 --set prepare.particle_damping_time=2 --set prepare.particle_damping=10
  fi
done

# 2. Time SPAN of loading from the same checkpoint REPS times (and LAMMPS in between).
lmp_rate() {  # cmodel -> particle-steps/s of the timed run
  local dir="$WORK/lmp"; mkdir -p "$dir"; cp "$HERE"/../shared/peers/lammps/{params.lmp,contact_model.lmp,in.bench.lmp,packing.data} "$dir"/
  (cd "$dir" && OMP_NUM_THREADS=1 lmp -in in.bench.lmp -var cmodel "$1" -var nsteps "$NSTEPS_LMP" -var nwarm 500 \
     -var erate 0.003 -log "log.$1" -screen none -nocite)
  # "Loop time of T on 1 procs for S steps with N atoms" of the timed run (the second run)
  grep "^Loop time" "$dir/log.$1" | sed -n 2p | awk '{print $9*$12/$4}'
}
declare -A RATES
for rep in $(seq "$REPS"); do
  for n in "${SIZES[@]}"; do
    cp "${PREP[$n]}" "$WORK/rep.h5"
    until=$(awk -v a="${T0[$n]}" -v b="$SPAN" 'BEGIN{print a+b}')
    line=$("$GS" resume "$WORK/rep.h5" --until "$until" --quiet --profile 2>&1 | grep '^profile:')
    rate=$(echo "$line" | sed 's/.*steps\/s, \([0-9.e+]*\) particle-steps\/s.*/\1/')
    RATES[$n]+="$rate "
  done
  if [ "${LAMMPS:-0}" = 1 ]; then
    RATES[lammps-granular]+="$(lmp_rate granular) "
    RATES[lammps-hooke]+="$(lmp_rate hooke) "
  fi
done
declare -A MED
for key in "${SIZES[@]}" lammps-granular lammps-hooke; do
  [ -n "${RATES[$key]:-}" ] || continue
  MED[$key]=$(echo "${RATES[$key]}" | tr ' ' '\n' | grep . | median)
  name=$key; [[ $key =~ ^[0-9]+$ ]] && name="grainscope-N$key"
  echo "$name particle_steps_per_s median=${MED[$key]} all=(${RATES[$key]% })"
done
if [ -n "${MED[16384]:-}" ] && [ -n "${MED[lammps-granular]:-}" ]; then
  awk -v g="${MED[16384]}" -v l="${MED[lammps-granular]}" -v h="${MED[lammps-hooke]}" \
    'BEGIN {printf "ratio grainscope-N16384 / lammps-granular = %.2f, / lammps-hooke = %.2f (1 core each, medians)\n", g/l, g/h}'
fi
