#!/usr/bin/env bash
# Two builds' step on the same state, side by side: A and B alternate ROUNDS times (each a
# grainscope_bench_step run of STEPS steps x 3 reps; its median), then the medians of the
# rounds and the ratio B/A of ns per particle-step (wall, and CPU of all threads). For a change
# that must not slow the step (a refactoring): run it with nothing else on the machine.
#   bench/ab_step.sh BENCH_STEP_A BENCH_STEP_B STATE.h5 [ROUNDS=5] [STEPS=2000] [THREADS=1]
set -euo pipefail
[ $# -ge 3 ] || { sed -n '2,7p' "$0" >&2; exit 2; }
A=$1 B=$2 STATE=$3 ROUNDS=${4:-5} STEPS=${5:-2000} THREADS=${6:-1}
for x in "$A" "$B"; do [ -x "$x" ] || { echo "ab_step: $x is not an executable" >&2; exit 2; }; done
[ -r "$STATE" ] || { echo "ab_step: cannot read $STATE" >&2; exit 2; }
one() { "$1" "$STATE" --steps "$STEPS" --reps 3 --threads "$THREADS" | awk '/^median:/ {print $2, $9}'; }
wa=(); wb=(); ca=(); cb=()
for ((k = 0; k < ROUNDS; ++k)); do
    read -r w c < <(one "$A"); wa+=("$w"); ca+=("$c")
    read -r w c < <(one "$B"); wb+=("$w"); cb+=("$c")
    echo "round $k: A ${wa[-1]} ns (cpu ${ca[-1]})   B ${wb[-1]} ns (cpu ${cb[-1]})"
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR] = $1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }
ma=$(median "${wa[@]}"); mb=$(median "${wb[@]}"); mca=$(median "${ca[@]}"); mcb=$(median "${cb[@]}")
echo "median of $ROUNDS rounds, ns per particle-step, $THREADS thread(s): A $ma (cpu $mca), B $mb (cpu $mcb)"
awk -v a="$ma" -v b="$mb" -v ca="$mca" -v cb="$mcb" 'BEGIN {printf "B/A: wall %.3f, cpu %.3f\n", b / a, cb / ca}'
