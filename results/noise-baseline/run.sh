#!/usr/bin/env bash
# The committed policies' chains under each part of dcil eval's noise model, f32 and int8:
# `bash results/noise-baseline/run.sh [DCIL]` prints the table of README.md (noise seeds
# 2,000,001-2,000,100, which no setting saw).
set -euo pipefail
cd "$(dirname "$0")/../.."
dcil=${1:-target/release/dcil}
runs=100 seed=2000001
levels=(
    "exact|"
    "action ±0.001|--action-noise 0.001"
    "action ±0.01|--action-noise 0.01"
    "action ±0.03|--action-noise 0.03"
    "sensor σ 0.005 position, 0.01 rest|--goal-noise 0.005 --state-noise 0.01"
    "action ±0.01 + sensor σ 0.005 / 0.01|--action-noise 0.01 --goal-noise 0.005 --state-noise 0.01"
    "sensor 1 tick late|--delay 1"
    "start σ 0.02|--start-noise 0.02"
)
echo "| noise | maze f32 | maze int8 | quadrotor f32 | quadrotor int8 |"
echo "|---|---|---|---|---|"
for l in "${levels[@]}"; do
    name=${l%%|*}; flags=${l#*|}
    row="| $name |"
    for blob in envs/maze/data/policy.dcil envs/maze/data/policy-int8.dcil envs/quad/data/policy.dcil envs/quad/data/policy-int8.dcil; do
        if [ -z "$flags" ]; then
            # shellcheck disable=SC2086
            strict=$("$dcil" eval "$blob" --json | python3 -c 'import json,sys; print(int(json.load(sys.stdin)["chain_strict"]) * 100)')
        else
            # shellcheck disable=SC2086
            strict=$("$dcil" eval "$blob" $flags --runs $runs --push-seed $seed --json | python3 -c 'import json,sys; print(json.load(sys.stdin)["chain_strict"])')
        fi
        row="$row $strict of 100 |"
    done
    echo "$row"
done
