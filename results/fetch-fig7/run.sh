#!/usr/bin/env bash
# The Figure-7 grid: `dcil train --env fetch` for demonstrations 1-10 x seed 1, five at a
# time on 2 cores; a stopped run resumes from its checkpoint, a finished one is skipped.
# Usage (from the repository root): bash results/fetch-fig7/run.sh [DEMOS...]
# Another grid: OUT=results/DIR FLAGS="--arrival-resets 0.5" JOBS=4 bash results/fetch-fig7/run.sh …
# DCIL=PATH: the dcil to run (default target/release/dcil, which must be built with `--features
# fetch`; a copy keeps a rebuild without it from stopping the grid).
set -euo pipefail
source target/mujoco/env.sh
out=${OUT:-results/fetch-fig7}
flags=${FLAGS:-}
mkdir -p "$out"
one() {
  local d=$1 dir=$out/demo-$1-seed-1
  if [ -f "$dir/summary.json" ]; then return 0; fi
  local resume=()
  if compgen -G "$out/.demo-$d-seed-1.partial-*" > /dev/null; then resume=(--resume); fi
  # shellcheck disable=SC2086 # FLAGS is a list of words
  RAYON_NUM_THREADS=1 "$dcil" train --env fetch --demo-seed "$d" --seed 1 \
    $flags --out "$dir" --json "${resume[@]}" >> "$out/log-$d.txt" 2>&1
}
dcil=${DCIL:-target/release/dcil}
export -f one; export out flags dcil
printf '%s\n' "${@:-1 2 3 4 5 6 7 8 9 10}" | tr ' ' '\n' | xargs -P "${JOBS:-5}" -I{} bash -c 'one {}'
