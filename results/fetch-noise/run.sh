#!/usr/bin/env bash
# The committed Fetch policy's chains under dcil eval's noise model, f32 and int8:
# `bash results/fetch-noise/run.sh [DCIL [BLOB_DIR]]` prints the table of README.md (noise seeds
# 2,000,001-2,000,100, which no setting saw). DCIL must be built with `--features fetch`
# (`source target/mujoco/env.sh` first); BLOB_DIR holds policy.dcil and policy-int8.dcil and
# what `dcil eval` finds the demonstration by (default: envs/fetch/data, the committed policy).
set -euo pipefail
cd "$(dirname "$0")/../.."
dcil=${1:-target/release/dcil}
dir=${2:-envs/fetch/data}
runs=100 seed=2000001
levels=(
    "exact|--action-noise 0"
    "start perturbed ×1 (box ±1 cm, ±0.05 rad; arm joints ±0.01 rad)|--start-perturb 1"
    "start perturbed ×0.5|--start-perturb 0.5"
    "action ±0.01|--action-noise 0.01"
    "start ×1 + action ±0.01 (the train-end noise)|--start-perturb 1 --action-noise 0.01"
    "sensor σ 1 mm on the gripper (goal coordinates)|--goal-noise 0.001"
    "sensor σ 0.001 on the rest (poses, velocities)|--state-noise 0.001"
    "sensor σ 0.001 on every input|--goal-noise 0.001 --state-noise 0.001"
    "sensor 1 tick late|--delay 1"
)
row() {
    # shellcheck disable=SC2086
    "$dcil" eval "$1" $2 --runs $runs --push-seed $seed --json \
        | python3 -c 'import json,sys; v=json.load(sys.stdin); print(v["chain_strict"], "/", v["chain_success"])'
}
echo "| noise | f32: strict chains / box placed, of $runs | int8: strict / placed |"
echo "|---|---|---|"
for l in "${levels[@]}"; do
    name=${l%%|*}; flags=${l#*|}
    row "$dir/policy.dcil" "$flags" > /tmp/fetch-noise-f32.$$ &
    b=$(row "$dir/policy-int8.dcil" "$flags")
    wait
    echo "| $name | $(cat /tmp/fetch-noise-f32.$$) | $b |"
done
rm -f /tmp/fetch-noise-f32.$$
