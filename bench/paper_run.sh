#!/usr/bin/env bash
# The paper's run (scenes/biaxial_paper.toml: N = 16384, the dynamic preparation, the loading
# to failure and on to the scene's stop) at THREADS threads, and its record: `info --json` of
# the run file wrapped with the machine and the segments that made it.
#
#   bench/paper_run.sh RUN.h5 > docs/paper-run.json
#
# RUN.h5 missing: `grainscope run` from the start; present and not finished: `grainscope resume`
# (a run may be taken in segments, e.g. `run ... --until 50` first); finished: only the record.
# Each segment's progress and `--profile` go to RUN.log; RUN.segments gets one JSON line per
# segment (command, commit of the build, UTC start and end, wall seconds, exit status), and the
# record lists them all (a segment run by hand can be added to that file as such a line).
# env: THREADS (2) BUILD (build) UNTIL (a run time to stop at; default: the scene's stop)
set -euo pipefail
HERE="$(cd "$(dirname "$0")/.." && pwd)"
BUILD=${BUILD:-$HERE/build}
GS="$BUILD/app/grainscope"
THREADS=${THREADS:-2}
[ $# -eq 1 ] || { echo "usage: $0 RUN.h5 > record.json" >&2; exit 2; }
RUN=$1
[ -x "$GS" ] || { echo "build first: cmake -S . -B build && cmake --build build -j2" >&2; exit 2; }
commit="$(git -C "$HERE" rev-parse --short=12 HEAD)$(git -C "$HERE" diff --quiet HEAD -- 2>/dev/null || echo -dirty)"
until_opt=()
[ -n "${UNTIL:-}" ] && until_opt=(--until "$UNTIL")

finished() { # the file's last segment ended at the scene's stop (the output taken whole first:
  # grep -q would close the pipe early, and pipefail would then count info's SIGPIPE as "no")
  [ -f "$RUN" ] || return 1
  local info
  info=$("$GS" info "$RUN" --json) || return 1
  grep -q '"last_stop": "done"' <<< "$info"
}
if ! finished; then
  if [ -f "$RUN" ]; then
    cmd=("$GS" resume "$RUN" --profile "${until_opt[@]}")
  else
    cmd=("$GS" run "$HERE/scenes/biaxial_paper.toml" -o "$RUN" --profile --set integrator.threads="$THREADS" "${until_opt[@]}")
  fi
  start_utc=$(date -u +%FT%TZ); t0=$(date +%s.%N)
  set +e
  "${cmd[@]}" >> "$RUN.log" 2>&1
  rc=$?
  set -e
  t1=$(date +%s.%N)
  printf '{"command": "%s", "commit": "%s", "start_utc": "%s", "end_utc": "%s", "wall_seconds": %.1f, "exit": %d}\n' \
    "${cmd[*]}" "$commit" "$start_utc" "$(date -u +%FT%TZ)" "$(echo "$t1 - $t0" | bc)" "$rc" >> "$RUN.segments"
  [ "$rc" -eq 0 ] || { echo "the segment ended with exit $rc: see $RUN.log" >&2; exit "$rc"; }
fi

info=$("$GS" info "$RUN" --json)
mem_gib=$(awk '/MemTotal/ { printf "%.1f", $2 / 1048576 }' /proc/meminfo)
echo "{"
echo "  \"generated_by\": \"bench/paper_run.sh\","
echo "  \"date_utc\": \"$(date -u +%FT%TZ)\","
echo "  \"machine\": {\"cpu\": \"$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')\", \"nproc\": $(nproc), \"memory_gib\": $mem_gib, \"os\": \"$(. /etc/os-release && echo "$PRETTY_NAME")\"},"
echo "  \"threads\": $THREADS,"
echo "  \"segments\": ["
[ -f "$RUN.segments" ] && sed 's/^/    /; $!s/$/,/' "$RUN.segments"
echo "  ],"
echo "  \"info\": $(echo "$info" | sed '2,$s/^/  /')"
echo "}"
