#!/usr/bin/env bash
# The held-out maze demonstrations (issue 15): demonstrations no default was tuned on (the
# defaults were chosen on RRT seeds 1-10 at clearance 0.2). Two halves: settings are chosen on
# `dev` only; `test` is what is reported. Each half: five RRT seeds at clearance 0.15, five at
# 0.1 (paths closer to the walls, tighter turns at the corridor ends), five jittered (std 0.02
# on every position), five smoothed (3 neighbours each side), full DCIL, seed 1, 1e5 env steps.
# A third half, `fresh` (RRT seeds 31-40), was made on 2026-12-18 after test's failures had been
# diagnosed, to report on demonstrations no trial had seen.
# Usage (from the repository root): bash results/maze-heldout/run.sh dev|test|fresh [FLAGS...]
# (FLAGS: settings under trial, e.g. --eps-dist 1.5; the output names them).
set -euo pipefail
half=${1:?dev, test or fresh}; shift
case $half in
  dev) a=11 b=15 c=16 d=20 ;;
  test) a=21 b=25 c=26 d=30 ;;
  fresh) a=31 b=35 c=36 d=40 ;;
  *) echo "dev, test or fresh" >&2; exit 2 ;;
esac
tag=$(echo "${*:-defaults}" | tr ' ' '_' | tr -d '-')
out=results/maze-heldout/$half-$tag
dcil=${DCIL:-target/release/dcil}
sweep() {
  local name=$1; shift
  RAYON_NUM_THREADS=${RAYON_NUM_THREADS:-1} "$dcil" sweep --variants full --seeds 1 --jobs 2 --resume --quiet \
    --out "$out/$name" "$@" | tee "$out/$name.md"
}
mkdir -p "$out"
sweep clearance-0.15 --demos "$a..$b" --demo-clearance 0.15 "$@"
sweep clearance-0.1 --demos "$c..$d" --demo-clearance 0.1 "$@"
sweep jitter-0.02 --demos "$a..$b" --demo-jitter 0.02 "$@"
sweep smooth-3 --demos "$a..$b" --demo-smooth 3 "$@"
