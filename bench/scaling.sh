#!/usr/bin/env bash
# Cost per particle-step and memory per disk against N, on periodic jammed packings: one base
# packing (a jammed frictional packing at p = 1, as the LAMMPS peer makes it) tiled k x k
# times (bench/tile_lammps_data.py), so that every N is the same physics (same radii,
# pressure, packing fraction, contacts per disk, dt) and only the size changes. The scene is
# scenes/lammps_compression.toml (periodic box under slow compression).
#   base      BASE_N = 16384: the peer's packing.data; any other N: LAMMPS prepares one with the
#             peer's in.prep.lmp (-var N BASE_N, 1 rank; about 1 min for 1024), kept in WORK
#   per N     a warm-up of NWARM steps (`run --until`, untimed), then REPS timed resumes of a copy
#             of it, each of max(MIN_STEPS, TARGET/N) steps, interleaved over the sizes;
#             the cost from `--profile`; the max RSS of each resume from /usr/bin/time -v
# Prints per N: the median ns per particle-step, its ratio to the median over all N (the aim:
# flat within 20 %), the max RSS and the memory per disk, (RSS(N) - RSS(N_min)) / (N - N_min).
#
#   bench/scaling.sh                 default K = 1 2 4 8 16 32 (N = 1024 .. 1048576 with BASE_N = 1024)
# env: BASE_N (1024) K ("1 2 4 8 16 32") REPS (3) NWARM (500) TARGET (2e8 particle-steps per timed
#      run) MIN_STEPS (200) THREADS (1) PEER (../shared/peers/lammps) WORK (scratch, created)
set -euo pipefail
HERE="$(cd "$(dirname "$0")/.." && pwd)"
GSBIN=${GSBIN:-$HERE/build/app/grainscope}
SCENE="$HERE/scenes/lammps_compression.toml"
PEER="$(cd "${PEER:-$HERE/../shared/peers/lammps}" && pwd)"
BASE_N=${BASE_N:-1024}; K=${K:-"1 2 4 8 16 32"}; REPS=${REPS:-3}; NWARM=${NWARM:-500}
TARGET=${TARGET:-2e8}; MIN_STEPS=${MIN_STEPS:-200}; THREADS=${THREADS:-1}
WORK=${WORK:-$(mktemp -d -t gs-scaling.XXXX)}
mkdir -p "$WORK"
[ -x "$GSBIN" ] || { echo "build first: cmake -S . -B build -DCMAKE_BUILD_TYPE=Release && cmake --build build -j2" >&2; exit 2; }
[ -x /usr/bin/time ] || { echo "needs /usr/bin/time (apt-get install -y time)" >&2; exit 2; }
median() { sort -g | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
commit="$(git -C "$HERE" rev-parse --short HEAD)$(git -C "$HERE" diff --quiet HEAD -- 2>/dev/null || echo -dirty)"
echo "# $(date -u +%FT%TZ) $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'), nproc=$(nproc), loadavg=$(cut -d' ' -f1-3 /proc/loadavg), $(awk '/MemTotal/ {printf "%.0f GiB", $2/1048576}' /proc/meminfo)"
echo "# grainscope $commit, BASE_N=$BASE_N, K=($K), REPS=$REPS, NWARM=$NWARM, TARGET=$TARGET, THREADS=$THREADS"

# 1. The base packing.
if [ "$BASE_N" = 16384 ]; then
  BASE="$PEER/packing.data"
else
  BASE="$WORK/base_$BASE_N.data"
  if [ ! -f "$BASE" ]; then
    command -v lmp > /dev/null || { echo "BASE_N=$BASE_N needs LAMMPS to prepare the packing (apt-get install -y lammps), or use BASE_N=16384" >&2; exit 2; }
    echo "# preparing a jammed packing of $BASE_N disks with LAMMPS ($PEER/in.prep.lmp) ..." >&2
    mkdir -p "$WORK/prep"
    cp "$PEER"/params.lmp "$PEER"/contact_model.lmp "$PEER"/in.prep.lmp "$WORK/prep/"
    (cd "$WORK/prep" && OMP_NUM_THREADS=1 lmp -in in.prep.lmp -var N "$BASE_N" -var out "$BASE" -log prep.log \
       -screen none -nocite)
    grep -E "^PREP done" "$WORK/prep/prep.log" | sed 's/^/# base packing: /'
  fi
fi

# 2. One tiled packing and one warm-up checkpoint per size.
DT=$(sed -n 's/^dt *= *\([0-9.eE+-]*\).*/\1/p' "$SCENE" | head -1)
TWARM=$(awk -v n="$NWARM" -v dt="$DT" 'BEGIN { printf "%.17g", n * dt }')
declare -A STEPS NOF
SIZES=()
for k in $K; do
  n=$((BASE_N * k * k))
  data="$WORK/tiled_$n.data"
  [ -f "$data" ] || python3 "$HERE/bench/tile_lammps_data.py" "$BASE" "$k" "$data"
  steps=$(awk -v t="$TARGET" -v n="$n" -v m="$MIN_STEPS" 'BEGIN { s = int(t / n); print (s < m) ? m : s }')
  STEPS[$n]=$steps
  echo "# N=$n: warm-up $NWARM steps, then $steps timed steps a repetition" >&2
  if ! OMP_NUM_THREADS=$THREADS "$GSBIN" run "$SCENE" -o "$WORK/warm_$n.h5" --force --quiet --until "$TWARM" \
       --set packing.file="$data" --set integrator.threads="$THREADS" --set run.steps=$((NWARM + steps)) \
       --set scene.name="scaling_$n" > "$WORK/warm_$n.log" 2>&1; then
    echo "N=$n unavailable: $(tail -1 "$WORK/warm_$n.log")"
    continue
  fi
  SIZES+=("$n")
done
[ ${#SIZES[@]} -gt 0 ] || { echo "nothing to time"; exit 1; }

# 3. Timed resumes, interleaved over the sizes.
declare -A COST RSS
for rep in $(seq "$REPS"); do
  for n in "${SIZES[@]}"; do
    f="$WORK/rep_$n.h5"
    cp "$WORK/warm_$n.h5" "$f"
    OMP_NUM_THREADS=$THREADS /usr/bin/time -v "$GSBIN" resume "$f" --quiet --profile > "$WORK/rep_$n.log" 2>&1 || {
      echo "N=$n: resume failed: $(tail -3 "$WORK/rep_$n.log")" >&2; continue; }
    COST[$n]+="$(sed -n 's/^profile:.* \([0-9.]*\) ns per particle-step.*/\1/p' "$WORK/rep_$n.log") "
    RSS[$n]+="$(sed -n 's/.*Maximum resident set size (kbytes): \([0-9]*\)/\1/p' "$WORK/rep_$n.log") "
    rm -f "$f"
  done
done

# 4. Summary.
OUT="$WORK/summary.txt"; : > "$OUT"
for n in "${SIZES[@]}"; do
  [ -n "${COST[$n]:-}" ] || continue
  c=$(echo "${COST[$n]}" | tr ' ' '\n' | grep . | median)
  r=$(echo "${RSS[$n]}" | tr ' ' '\n' | grep . | median)
  echo "$n $c $r ${COST[$n]% }" >> "$OUT"
done
python3 - "$OUT" <<'PY'
import statistics as st, sys
rows = [l.split() for l in open(sys.argv[1]) if l.strip()]
rows = [(int(r[0]), float(r[1]), float(r[2]), r[3:]) for r in rows]
if not rows:
    sys.exit("no timings")
mid = st.median(r[1] for r in rows)
n0, _, rss0, _ = rows[0]
for n, c, rss, all_ in rows:
    per = f"{(rss - rss0) * 1024 / (n - n0):.0f} B" if n > n0 else "(baseline)"
    print(f"grainscope-N{n} ns_per_particle_step median={c:.4g} ratio_to_median={c / mid:.2f} "
          f"max_rss={rss / 1024:.1f} MiB memory_per_disk={per} all=({' '.join(all_)})")
cs = [r[1] for r in rows]
print(f"spread max/min of the medians = {max(cs) / min(cs):.2f} (aim: within 1.20)")
PY
echo "# raw results and logs: $WORK"
