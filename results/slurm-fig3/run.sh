#!/usr/bin/env bash
# Issue 16: one real grid through Slurm on this machine against the same grid run by
# `dcil sweep --jobs 2`. The grid is a part of Figure 3 (the ablation): demonstrations 1-2,
# seed 1, the four variants, 1e5 env steps at most. The one-node cluster is `ci.sh slurm-up`'s
# (2 CPUs, tasks of 1 CPU: two at a time, as the local sweep's two jobs).
# Usage (from the repository root, as root): bash results/slurm-fig3/run.sh
set -euo pipefail
grid=(--demos 1..2 --seeds 1 --variants full,no-overshoot,no-bonus,neither --quiet)
dcil=$(realpath "${DCIL:-target/release/dcil}")
out=$PWD/results/slurm-fig3
cluster=$PWD/target/slurm-grid
bash ci.sh slurm-up "$cluster" > /dev/null
export SLURM_CONF=$cluster/slurm.conf
trap 'bash ci.sh slurm-down "$cluster"' EXIT
now() { date +%s.%N; }
t0=$(now)
"$dcil" sweep "${grid[@]}" --out "$out/slurm" --slurm --mem 2G --time 01:00:00
sbatch --wait --parsable "$out/slurm/slurm/sweep.sbatch" > /dev/null
t1=$(now)
"$dcil" sweep "${grid[@]}" --out "$out/slurm" --collect > /dev/null
RAYON_NUM_THREADS=1 "$dcil" sweep "${grid[@]}" --out "$out/local" --jobs 2 --fresh > /dev/null
t2=$(now)
cols=1-5,7,10-
same=no
diff -q <(cut -d, -f"$cols" "$out/local/runs.csv") <(cut -d, -f"$cols" "$out/slurm/runs.csv") > /dev/null && same=yes
printf 'grid: %s\nSlurm array (2 tasks at a time, 1 CPU each): %.0f s\ndcil sweep --jobs 2 (RAYON_NUM_THREADS=1, 1 CPU each): %.0f s\nrows equal but for wall times: %s\n' \
    "${grid[*]}" "$(echo "$t1 - $t0" | bc)" "$(echo "$t2 - $t1" | bc)" "$same" | tee "$out/wall.txt"
