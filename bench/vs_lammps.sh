#!/usr/bin/env bash
# grainscope against LAMMPS on the identical work: the peer workload of $PEER (RESULTS.md there):
# the peer's 16384-disk packing (packing.data), periodic box, uniaxial compression of the box
# height (LAMMPS `fix deform 1 y erate -0.003 remap x`), the project's contact law, dt = t_c/50;
# NWARM warm-up steps (not timed: they load the tangential springs, which the data file lacks),
# then NSTEPS timed steps.
#   grainscope  scenes/lammps_compression.toml at each of THREADS (--set integrator.threads=T):
#               run to the end of the warm-up once per thread count (a checkpoint), then each
#               repetition resumes a copy of it and times the rest (`resume --profile`)
#   LAMMPS      `pair granular` (exact) and `gran/hooke/history` (mass-mapped damping) on each of
#               RANKS MPI ranks, the lmp invocation of $PEER/run.sh; the timed run's "Loop time"
# Repetitions are interleaved (machine noise hits every configuration alike). Prints per
# configuration the median, min and max of REPS, the pressure at the end (LAMMPS: BENCH_END P=,
# 1.1885 in RESULTS.md; grainscope: the series column `pressure` at the last row, from `info
# --json`), then the ratios of the medians, grainscope over LAMMPS, for equal cores.
#
#   bench/vs_lammps.sh
# env: REPS (5) NWARM (2000) NSTEPS (20000; must exceed NWARM: the LAMMPS log's timed run is
#      its longest) ERATE (0.003) THREADS ("1 2") RANKS ("1 2") PEER (../shared/peers/lammps
#      beside the repository) WORK (scratch directory, created when missing) GS=0 (LAMMPS only)
#      LAMMPS=0 (grainscope only) GS_SET (more `--set KEY=VALUE` for grainscope's run, space
#      separated: GS_SET="neighbor.adaptive=false" times the fixed skin of LAMMPS, 0.2857 r_max)
set -euo pipefail
HERE="$(cd "$(dirname "$0")/.." && pwd)"
GSBIN=${GSBIN:-$HERE/build/app/grainscope}
SCENE="$HERE/scenes/lammps_compression.toml"
PEER="$(cd "${PEER:-$HERE/../shared/peers/lammps}" && pwd)"
REPS=${REPS:-5}; NWARM=${NWARM:-2000}; NSTEPS=${NSTEPS:-20000}; ERATE=${ERATE:-0.003}
THREADS=${THREADS:-"1 2"}; RANKS=${RANKS:-"1 2"}
WORK=${WORK:-$(mktemp -d -t vs-lammps.XXXX)}
mkdir -p "$WORK/lmp"
[ "$NSTEPS" -gt "$NWARM" ] || { echo "NSTEPS ($NSTEPS) must exceed NWARM ($NWARM)" >&2; exit 2; }
[ -f "$PEER/packing.data" ] || { echo "no $PEER/packing.data: set PEER to the LAMMPS peer folder" >&2; exit 2; }
RESULTS="$WORK/results.txt"; : > "$RESULTS"

commit="$(git -C "$HERE" rev-parse --short HEAD)$(git -C "$HERE" diff --quiet HEAD -- 2>/dev/null || echo -dirty)"
echo "# $(date -u +%FT%TZ) $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'), nproc=$(nproc), loadavg=$(cut -d' ' -f1-3 /proc/loadavg)"
echo "# grainscope $commit${GS_SET:+ (--set $GS_SET)}, REPS=$REPS, NWARM=$NWARM, NSTEPS=$NSTEPS, ERATE=$ERATE, packing $PEER/packing.data"

# ---- grainscope ----
GS_OK=()
GS_EXTRA=()
for kv in ${GS_SET:-}; do GS_EXTRA+=(--set "$kv"); done
if [ "${GS:-1}" = 1 ]; then
  [ -x "$GSBIN" ] || { echo "build first: cmake -S . -B build -DCMAKE_BUILD_TYPE=Release && cmake --build build -j2" >&2; exit 2; }
  # The warm-up ends at NWARM dt (the scene's explicit dt; --until stops within half a step of it).
  DT=$(sed -n 's/^dt *= *\([0-9.eE+-]*\).*/\1/p' "$SCENE" | head -1)
  TWARM=$(awk -v n="$NWARM" -v dt="$DT" 'BEGIN { printf "%.17g", n * dt }')
  for t in $THREADS; do
    if OMP_NUM_THREADS=$t "$GSBIN" run "$SCENE" -o "$WORK/warm_t$t.h5" --force --quiet --until "$TWARM" \
         --set packing.file="$PEER/packing.data" --set integrator.threads="$t" \
         --set run.steps=$((NWARM + NSTEPS)) --set deform.erate_y=-"$ERATE" "${GS_EXTRA[@]}" > "$WORK/warm_t$t.log" 2>&1; then
      GS_OK+=("$t")
    else
      echo "grainscope-${t}thread unavailable: $(tail -1 "$WORK/warm_t$t.log")"
    fi
  done
fi
gs_rep() {  # threads rep
  local t=$1 f="$WORK/rep_t$1.h5" line
  cp "$WORK/warm_t$t.h5" "$f"
  line=$(OMP_NUM_THREADS=$t "$GSBIN" resume "$f" --quiet --profile 2>&1 | grep '^profile:') || {
    echo "grainscope-${t}thread: resume failed" >&2; return 0; }
  local p
  p=$("$GSBIN" info --json "$f" | python3 -c 'import json, sys
v = json.load(sys.stdin).get("pressure_end")
print("nan" if v is None else repr(v))')
  # "profile: S steps in W s (R steps/s, P particle-steps/s, ...)"
  echo "$line" | python3 -c 'import re, sys
m = re.match(r"profile: (\d+) steps in ([0-9.]+) s \(([0-9.]+) steps/s, ([0-9.e+]+) particle-steps/s", sys.stdin.read())
s, w, sps, ps = m.groups()
print(f"grainscope-'"$t"'thread '"$2"' {ps} {sps} {w} {s} '"$p"'")' >> "$RESULTS"
}

# ---- LAMMPS ----
LMP_OK=0
if [ "${LAMMPS:-1}" = 1 ]; then
  if command -v lmp > /dev/null; then
    cp "$PEER"/params.lmp "$PEER"/contact_model.lmp "$PEER"/in.bench.lmp "$PEER"/packing.data "$WORK/lmp/"
    echo "# $(lmp -h 2>&1 | sed -n 2p | sed 's/^ *//')"
    LMP_OK=1
  else
    echo "lammps unavailable: no lmp (apt-get install -y lammps)"
  fi
fi
lmp_rep() {  # cmodel ranks rep
  local log="$WORK/lmp/log.$1.$2.$3" run=(lmp)
  [ "$2" -gt 1 ] && run=(mpirun --allow-run-as-root -np "$2" --bind-to core --mca btl self,vader lmp)
  (cd "$WORK/lmp" && OMP_NUM_THREADS=1 "${run[@]}" -in in.bench.lmp -var data packing.data -var nsteps "$NSTEPS" \
     -var nwarm "$NWARM" -var erate "$ERATE" -var cmodel "$1" -log "$log" -screen none -nocite) > /dev/null 2>&1 || {
    echo "lammps-$1-$2rank: lmp failed (log $log)" >&2; return 0; }
  local p
  p=$(sed -n 's/^BENCH_END P=\([0-9.eE+-]*\).*/\1/p' "$log")
  # parse_log.py: loop_s steps nprocs natoms ...
  python3 "$PEER/parse_log.py" "$log" | awk -v name="lammps-$1-$2rank" -v rep="$3" -v p="${p:-nan}" \
    '{ printf "%s %s %.6g %.6g %s %s %s\n", name, rep, $4 * $2 / $1, $2 / $1, $1, $2, p }' >> "$RESULTS"
}

for rep in $(seq "$REPS"); do
  for t in "${GS_OK[@]}"; do gs_rep "$t" "$rep"; done
  if [ "$LMP_OK" = 1 ]; then
    for cm in granular hooke; do for r in $RANKS; do lmp_rep "$cm" "$r" "$rep"; done; done
  fi
done

# ---- summary: name rep particle_steps_per_s steps_per_s wall_s steps P ----
python3 - "$RESULTS" <<'PY'
import math, statistics as st, sys
rows = {}
for line in open(sys.argv[1]):
    t = line.split()
    rows.setdefault(t[0], []).append((float(t[2]), float(t[3]), float(t[4]), int(t[5]), float(t[6])))
med = {}
for name, r in rows.items():
    ps = sorted(x[0] for x in r)
    med[name] = st.median(ps)
    pend = [x[4] for x in r]
    pvals = sorted(set(f"{p:.8g}" for p in pend))
    print(f"{name} particle_steps_per_s median={med[name]:.4g} min={ps[0]:.4g} max={ps[-1]:.4g} "
          f"(of {len(r)}; steps/s={st.median(x[1] for x in r):.1f}, timed steps={r[0][3]}, "
          f"wall_s~{st.median(x[2] for x in r):.2f}) P_end={','.join(pvals)}")
def ratio(a, b):
    if a in med and b in med:
        print(f"ratio {a} / {b} = {med[a] / med[b]:.2f}")
for cores in (1, 2):
    for lm in ("hooke", "granular"):
        ratio(f"grainscope-{cores}thread", f"lammps-{lm}-{cores}rank")
ref = [x[4] for x in rows.get("lammps-granular-1rank", [])]
for name, r in rows.items():
    if name.startswith("grainscope") and ref and not math.isnan(r[0][4]):
        print(f"pressure {name} P_end={r[0][4]:.6g} vs lammps-granular-1rank {ref[0]:.6g}: "
              f"relative difference {(r[0][4] - ref[0]) / ref[0]:+.2e}")
PY
echo "# raw results and logs: $WORK"
