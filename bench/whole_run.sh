#!/usr/bin/env bash
# A whole biaxial run (preparation and loading to the scene's stop) timed phase by phase:
# particle-steps/s of the compression (global damping, phase 0), the grain damping (phase 1)
# and the loading (phase 2), each with `--profile`'s time per stage of the step.
# The run is cut into one segment per phase: `run --until T1`, `resume --until T2`, `resume`
# (T1 = prepare.global_damping_time, T2 = T1 + prepare.particle_damping_time, from the scene
# and SETS), each with --profile. Resume is bit-identical, so the three segments are the one
# run; each profile covers exactly one phase (within a step) and includes what the recorder
# does during it (rows, checkpoints), as a user's run has it.
#
#   bench/whole_run.sh [SCENE]        default scenes/biaxial_small.toml
# env: N (packing.n; default the scene's) THREADS (1; integrator.threads) REPS (1; whole runs,
#      medians per phase) T_END (stop the loading at this run time; default the scene's stop)
#      FILM=1 (keep the scene's [render]; default off) SETS ("section.key=value ..." more
#      overrides) WORK (scratch directory, created when missing)
set -euo pipefail
HERE="$(cd "$(dirname "$0")/.." && pwd)"
GSBIN=${GSBIN:-$HERE/build/app/grainscope}
SCENE="${1:-$HERE/scenes/biaxial_small.toml}"
THREADS=${THREADS:-1}; REPS=${REPS:-1}
WORK=${WORK:-$(mktemp -d -t gs-whole-run.XXXX)}
mkdir -p "$WORK"
[ -x "$GSBIN" ] || { echo "build first: cmake -S . -B build -DCMAKE_BUILD_TYPE=Release && cmake --build build -j2" >&2; exit 2; }
ARGS=(--set integrator.threads="$THREADS")
[ -n "${N:-}" ] && ARGS+=(--set packing.n="$N")
[ "${FILM:-0}" = 1 ] || ARGS+=(--set 'render.views=[]')
for s in ${SETS:-}; do ARGS+=(--set "$s"); done
commit="$(git -C "$HERE" rev-parse --short HEAD)$(git -C "$HERE" diff --quiet HEAD -- 2>/dev/null || echo -dirty)"
echo "# $(date -u +%FT%TZ) $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'), nproc=$(nproc), loadavg=$(cut -d' ' -f1-3 /proc/loadavg)"
echo "# grainscope $commit, scene $(basename "$SCENE"), N=${N:-scene default}, THREADS=$THREADS, REPS=$REPS, T_END=${T_END:-scene default}, SETS=${SETS:-none}"

# The phase boundaries: the scene's [prepare] times (defaults of engine/params.h), overrides applied.
read -r T1 T2 < <(python3 - "$SCENE" ${SETS:-} <<'PY'
import sys, tomllib
scene = tomllib.load(open(sys.argv[1], "rb")).get("prepare", {})
for s in sys.argv[2:]:
    key, _, value = s.partition("=")
    sec, _, k = key.partition(".")
    if sec == "prepare":
        try:
            scene[k] = float(value)
        except ValueError:
            pass
g = float(scene.get("global_damping_time", 10.0))
p = float(scene.get("particle_damping_time", 40.0))
print(repr(g), repr(g + p))
PY
)
echo "# phases: global damping t < $T1, grain damping t < $T2, then loading"

RESULTS="$WORK/results.txt"; : > "$RESULTS"
segment() {  # rep phase-name command...
  local rep=$1 name=$2; shift 2
  local log="$WORK/seg_${rep}_$name.log"
  "$@" > "$log" 2>&1 || { echo "$name: grainscope failed: $(tail -2 "$log")" >&2; exit 1; }
  local p1 p2
  p1=$(grep '^profile:' "$log"); p2=$(grep -A1 '^profile:' "$log" | tail -1 | sed 's/^ *//')
  echo "$p1" | python3 -c 'import re, sys
m = re.match(r"profile: (\d+) steps in ([0-9.]+) s \(([0-9.]+) steps/s, ([0-9.e+]+) particle-steps/s, ([0-9.]+) ns", sys.stdin.read())
print("'"$name $rep"'", *m.groups())' >> "$RESULTS"
  echo "$name $rep stages: $p2" >> "$WORK/stages.txt"
}
: > "$WORK/stages.txt"
for rep in $(seq "$REPS"); do
  f="$WORK/run_$rep.h5"
  segment "$rep" compression "$GSBIN" run "$SCENE" -o "$f" --force --quiet --profile --until "$T1" "${ARGS[@]}"
  segment "$rep" grain-damping "$GSBIN" resume "$f" --quiet --profile --until "$T2"
  if [ -n "${T_END:-}" ]; then
    segment "$rep" loading "$GSBIN" resume "$f" --quiet --profile --until "$T_END"
  else
    segment "$rep" loading "$GSBIN" resume "$f" --quiet --profile
  fi
  "$GSBIN" info "$f" | grep -E "^  (N = |failure at|failure:|steps/s|wall time)" | sed "s/^/# run $rep:/"
done

# name rep steps wall steps_per_s particle_steps_per_s ns
python3 - "$RESULTS" "$WORK/stages.txt" <<'PY'
import statistics as st, sys
rows = {}
for l in open(sys.argv[1]):
    t = l.split()
    rows.setdefault(t[0], []).append([float(x) for x in t[2:]])
stages = {}
for l in open(sys.argv[2]):
    name, rep, _, text = l.split(" ", 3)
    stages.setdefault(name, []).append(text.strip())
total_steps = total_wall = 0
for name in ("compression", "grain-damping", "loading"):
    r = rows.get(name)
    if not r:
        continue
    ps = sorted(x[3] for x in r)
    steps, wall = st.median(x[0] for x in r), st.median(x[1] for x in r)
    total_steps += steps
    total_wall += wall
    print(f"phase {name} particle_steps_per_s median={st.median(ps):.4g} min={ps[0]:.4g} max={ps[-1]:.4g} "
          f"(of {len(r)}; {steps:.0f} steps in {wall:.1f} s, {st.median(x[4] for x in r):.1f} ns per particle-step)")
    print(f"  stages ({name}, run 1): {stages[name][0]}")
if total_wall > 0:
    print(f"whole run: {total_steps:.0f} steps in {total_wall:.1f} s (medians of the phases added)")
PY
echo "# raw results and logs: $WORK"
