#!/usr/bin/env bash
# Issue 32's before/after: the maze policies `dcil train` exports, before and after training
# for robustness, under each part of the noise model, f32 and int8, on the 30-run grid
# (demonstrations 1-10 x seeds 1-3) and on the held-out halves `test` and `fresh` (20 runs each,
# as results/maze-heldout/run.sh makes them). Settings were chosen on the `dev` half only.
#
# Usage (from the repository root):
#   bash results/maze-robust/run.sh train CONFIG SET   # CONFIG: before | after | dcil2; SET: grid | test | fresh | dev
#   bash results/maze-robust/run.sh eval CONFIG SET    # every exported blob at every noise level -> CONFIG-SET.csv
#   bash results/maze-robust/run.sh table              # the tables of README.md, from the CSVs
# Runs go to target/maze-robust/CONFIG/SET/ (kept there: only the CSVs are committed); a run
# with a summary.json is not trained again. Noise seeds 2,000,001-2,000,100 (pushes: the same),
# which no setting saw; the stop rule's own seeds are 5,000,001 on.
set -euo pipefail
cd "$(dirname "$0")/../.."
dcil=${DCIL:-target/release/dcil}
here=results/maze-robust
# `before`: the defaults until issue 32 (the first chain ends the run, no smoothness, exact
# starts); `after`: today's defaults; `dcil2`: today's defaults with DCIL-II's bootstrap
# (issue 33's side by side).
flags_of() {
    case $1 in
        before) echo "--robust-runs 0 --smooth-weight 0 --start-noise 0 --start-noise-rest 0" ;;
        after) echo "" ;;
        dcil2) echo "--bonus dcil2" ;;
        *) echo "CONFIG is before, after or dcil2" >&2; exit 2 ;;
    esac
}
# One line per run: NAME and its `dcil train` flags.
runs_of() {
    case $1 in
        grid) for d in $(seq 1 10); do for s in 1 2 3; do echo "d$d-s$s --demo-seed $d --seed $s"; done; done ;;
        dev|test|fresh)
            case $1 in dev) a=11 c=16 ;; test) a=21 c=26 ;; fresh) a=31 c=36 ;; esac
            for d in $(seq $a $((a + 4))); do echo "c0.15-d$d --demo-seed $d --demo-clearance 0.15"; done
            for d in $(seq $c $((c + 4))); do echo "c0.1-d$d --demo-seed $d --demo-clearance 0.1"; done
            for d in $(seq $a $((a + 4))); do echo "jitter-d$d --demo-seed $d --demo-jitter 0.02"; done
            for d in $(seq $a $((a + 4))); do echo "smooth-d$d --demo-seed $d --demo-smooth 3"; done ;;
        *) echo "SET is grid, dev, test or fresh" >&2; exit 2 ;;
    esac
}
levels=(
    "exact|"
    "action ±0.001|--action-noise 0.001"
    "action ±0.01|--action-noise 0.01"
    "action ±0.03|--action-noise 0.03"
    "sensor σ 0.005 / 0.01 rad|--goal-noise 0.005 --state-noise 0.01"
    "action ±0.01 + sensor (the target)|--action-noise 0.01 --goal-noise 0.005 --state-noise 0.01"
    "sensor 1 tick late|--delay 1"
    "sensor 1 tick late predicted|--delay 1 --predict"
    "the target + 1 tick late predicted|--action-noise 0.01 --goal-noise 0.005 --state-noise 0.01 --delay 1 --predict"
    "1 push ≤ 0.4 ±1 rad forward only|--pushes 1 --push-radius 0.4 --push-turn 1 forward_only"
    "1 push ≤ 0.4 ±1 rad recovery|--pushes 1 --push-radius 0.4 --push-turn 1 with_recovery"
    "2 pushes ≤ 0.4 ±1 rad forward only|--pushes 2 --push-radius 0.4 --push-turn 1 forward_only"
    "2 pushes ≤ 0.4 ±1 rad recovery|--pushes 2 --push-radius 0.4 --push-turn 1 with_recovery"
)
strict_of() { # BLOB FLAGS -> strict chains of 100 (pushes: runs that reached the last goal, by the chain named last)
    local blob=$1; shift
    if [ $# -eq 0 ]; then
        "$dcil" eval "$blob" --json | python3 -c 'import json,sys; print(int(json.load(sys.stdin)["chain_strict"]) * 100)'
    elif [ "$1" = --pushes ]; then
        local chain=${*: -1}
        "$dcil" eval "$blob" "${@:1:$#-1}" --runs 100 --push-seed 2000001 --json | python3 -c 'import json,sys; print(json.load(sys.stdin)[sys.argv[1]]["chain_done"])' "$chain"
    else
        "$dcil" eval "$blob" "$@" --runs 100 --push-seed 2000001 --json | python3 -c 'import json,sys; print(json.load(sys.stdin)["chain_strict"])'
    fi
}
case ${1:?train, eval or table} in
    train)
        config=${2:?before, after or dcil2}; set_=${3:?grid, dev, test or fresh}
        extra=$(flags_of "$config")
        out=target/maze-robust/$config/$set_
        mkdir -p "$out"
        # shellcheck disable=SC2086
        runs_of "$set_" | RAYON_NUM_THREADS=1 xargs -P "${JOBS:-2}" -L1 bash -c '
            name=$1; shift
            [ -f "'"$out"'/$name/summary.json" ] || "'"$dcil"'" train "$@" '"$extra"' --out "'"$out"'/$name" --force --quiet >/dev/null
            echo "$name done"' _
        ;;
    eval)
        config=${2:?before, after or dcil2}; set_=${3:?grid, dev, test or fresh}
        out=target/maze-robust/$config/$set_
        csv=$here/$config-$set_.csv
        {
            printf 'run,first_chain,policy_from_step,wall_to_policy'
            for l in "${levels[@]}"; do n=${l%%|*}; printf ',f32 %s,int8 %s' "$n" "$n"; done
            echo
            runs_of "$set_" | while read -r name _; do
                s=$out/$name/summary.json
                printf '%s,%s' "$name" "$(python3 -c 'import json,sys; s=json.load(open(sys.argv[1])); print(s["env_steps_to_first_chain"] or "", s["policy_from_step"], round(s.get("wall_seconds_to_policy") or 0, 1), sep=",")' "$s")"
                for l in "${levels[@]}"; do
                    # shellcheck disable=SC2086
                    printf ',%s,%s' "$(strict_of "$out/$name/policy.dcil" ${l#*|})" "$(strict_of "$out/$name/policy-int8.dcil" ${l#*|})"
                done
                echo
            done
        } > "$csv.tmp"
        mv "$csv.tmp" "$csv"
        echo "wrote $csv"
        ;;
    table) python3 "$here/table.py" "$here" ;;
    *) echo "train, eval or table" >&2; exit 2 ;;
esac
