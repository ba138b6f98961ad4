#!/bin/bash
# Paired speed grid: for each of demos 1-10 x seeds 1-3, the build before (A) and after (B)
# run one after the other, so both see the same machine; prints one row per run and the
# medians. Usage: run.sh DCIL_A DCIL_B > runs.txt
set -euo pipefail
a=$1; b=$2
for d in $(seq 1 10); do for s in 1 2 3; do for bin in "$a" "$b"; do
  RAYON_NUM_THREADS=2 "$bin" train --demo-seed "$d" --seed "$s" --out "/tmp/paired-run" --force --quiet --json 2>/dev/null | tail -1 |
    python3 -c "import json,sys; r=json.load(sys.stdin); print('$(basename "$bin")', $d, $s, r['env_steps_to_first_chain'], r['wall_seconds_to_first_chain'], r['chain_strict'])"
done; done; done
