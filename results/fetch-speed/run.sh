#!/usr/bin/env bash
# Issue 33's speed table: Fetch env steps per second of the whole training loop (collect, SAC
# update with the chaining bonus, 2 evaluations) at several update schedules, on this machine's
# cores. `sac.train_every K`: a round of updates every K env steps, so K = 4 makes a quarter of
# the gradient steps; a larger batch gives each the samples of K.
# Usage (from the repository root, a `dcil` built with `--features fetch`):
#   bash results/fetch-speed/run.sh [DCIL [REPEATS]]
# Each row is REPEATS (default 3) `dcil train --env fetch` runs of 11,000 env steps (1,000 of
# random actions first, evaluations at 5,000 and 10,000), seed 1, demonstration 1, the rows'
# runs interleaved (this machine's speed drifts by 2x within minutes): the median and the range.
set -euo pipefail
cd "$(dirname "$0")/../.."
source target/mujoco/env.sh
dcil=${1:-target/release/dcil}
repeats=${2:-3}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
# Each row: K, the batch, and how the loop runs: `false`, in turn; `true`, the updates beside the
# env steps (`dcil.overlap_updates`); `pair`, two runs in turn side by side with one thread each
# (how the grid runs), the sum of their rates.
rows=("1 128 false" "1 128 true" "1 128 pair" "2 128 false" "4 128 false" "4 512 false")
rate() { # K BATCH OVERLAP OUT [THREADS]
    local threads=()
    if [ -n "${5:-}" ]; then threads=("RAYON_NUM_THREADS=$5"); fi
    env "${threads[@]}" "$dcil" train --env fetch --max-steps 11000 --learning-starts 1000 \
        --train-every "$1" --batch-size "$2" --overlap-updates "$3" --out "$4" --force --quiet \
        --json 2>/dev/null | tail -n 1 \
        | python3 -c 'import json,sys; print(json.load(sys.stdin)["env_steps_per_second"])'
}
for r in $(seq "$repeats"); do
    for row in "${rows[@]}"; do
        set -- $row
        if [ "$3" = pair ]; then
            rate "$1" "$2" false "$out/a" 1 > "$out/a.rate" &
            rate "$1" "$2" false "$out/b" 1 > "$out/b.rate"
            wait
            v=$(python3 -c 'import sys; print(sum(float(open(f).read()) for f in sys.argv[1:]))' "$out/a.rate" "$out/b.rate")
        else
            v=$(rate "$1" "$2" "$3" "$out/r")
        fi
        echo "$1 $2 $3 $v" >> "$out/rates"
    done
done
python3 - "$out/rates" "${rows[@]}" <<'PY'
import statistics, sys
rates = {}
for line in open(sys.argv[1]):
    k, b, o, v = line.split()
    rates.setdefault((k, b, o), []).append(float(v))
print("| update schedule | batch | gradient steps per env step | env steps/s (median) | range |")
print("|---|---|---|---|---|")
for row in sys.argv[2:]:
    k, b, o = row.split()
    v = rates[(k, b, o)]
    every = "every env step" if k == "1" else f"every {k} env steps"
    beside = {"true": ", beside the next env step (`--overlap-updates true`)",
              "pair": "; two runs side by side, one thread each (the sum)"}.get(o, "")
    print(f"| a round {every}{beside} | {b} | {1 / int(k):g} | {statistics.median(v):.0f} | {min(v):.0f}–{max(v):.0f} |")
PY
