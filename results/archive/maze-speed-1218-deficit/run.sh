#!/bin/bash
# Paired grid of two settings of one build: for each of demos 1-10 x seeds 1-3, `dcil train`
# with FLAGS_A and then with FLAGS_B, one after the other, so both see the same machine;
# prints one row per run (label, demo, seed, env steps and seconds to the first chain, strict).
# Usage: run.sh DCIL "FLAGS_A" "FLAGS_B" > runs.txt, then
# python3 results/archive/maze-speed-1218-paired/summary.py runs.txt
set -euo pipefail
dcil=$1; a=$2; b=$3
for d in $(seq 1 10); do for s in 1 2 3; do for flags in "$a" "$b"; do
  # shellcheck disable=SC2086 # the flags are words
  RAYON_NUM_THREADS=2 "$dcil" train --demo-seed "$d" --seed "$s" $flags --out "/tmp/paired-run" --force --quiet --json 2>/dev/null | tail -1 |
    python3 -c "import json,sys; r=json.load(sys.stdin); print('${flags:-defaults}'.replace(' ', '_'), $d, $s, r['env_steps_to_first_chain'], r['wall_seconds_to_first_chain'], r['chain_strict'])"
done; done; done
