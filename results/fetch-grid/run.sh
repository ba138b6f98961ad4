#!/usr/bin/env bash
# Issue 33's Figure-7 grid: `dcil sweep --env fetch` over expert demonstrations 1-5 x seeds 1-5,
# full DCIL, at most 1e6 env steps a run (the paper's budget), two runs at a time on 2 cores.
# The sweep records each finished run in OUT/runs.jsonl (commit it as runs finish): a stopped
# grid goes on with the runs not recorded (a run stopped in the middle goes on from its
# checkpoint in OUT/checkpoints/ where that is still there, else from the start).
# Usage (from the repository root, a `dcil` built with `--features fetch`):
#   DCIL=PATH OUT=results/fetch-grid FLAGS="--goal fingers ..." bash results/fetch-grid/run.sh [DEMOS [SEEDS]]
# FLAGS default to the settings chosen on the dev demonstrations 1-2 (docs/results.md).
set -euo pipefail
cd "$(dirname "$0")/../.."
source target/mujoco/env.sh
dcil=${DCIL:-target/release/dcil}
out=${OUT:-results/fetch-grid}
flags=${FLAGS:---goal fingers --start-perturb 1 --norm-std-floor 0.01}
resume=()
if [ -f "$out/runs.jsonl" ]; then resume=(--resume); fi
# shellcheck disable=SC2086 # FLAGS is a list of words
RAYON_NUM_THREADS=1 "$dcil" sweep --env fetch --demos "${1:-1..5}" --seeds "${2:-1..5}" \
    --variants full $flags --max-steps "${MAX_STEPS:-1000000}" --jobs "${JOBS:-2}" --quiet \
    --out "$out" "${resume[@]}"
