#!/usr/bin/env bash
# dcil's checks, cheapest first. `bash ci.sh all` is what CI runs (through .ci/run);
# `bash ci.sh STAGE` runs one stage: setup fmt clippy nostd test slurm qemu fetch pil fuzz docs;
# each installs what it needs (fetch and pil: MuJoCo; fetch runs pil). `bash ci.sh mujoco`
# installs MuJoCo and the Fetch assets alone.
# `bash ci.sh policy` (not part of `all`) re-makes the committed maze policy.
set -euo pipefail
cd "$(dirname "$0")"

# Where cargo puts what it builds: a shared CARGO_TARGET_DIR when one is set (made absolute,
# since the firmware is built from its own folder), else each workspace's own target/.
if [ -n "${CARGO_TARGET_DIR:-}" ]; then
    case "$CARGO_TARGET_DIR" in /*) ;; *) CARGO_TARGET_DIR="$PWD/$CARGO_TARGET_DIR" ;; esac
    export CARGO_TARGET_DIR
fi
HOST_OUT="${CARGO_TARGET_DIR:-$PWD/target}"
FW_OUT="${CARGO_TARGET_DIR:-$PWD/firmware/target}"

NOSTD_TARGETS=(thumbv7em-none-eabihf thumbv6m-none-eabi riscv32imac-unknown-none-elf)

# Each stage's header tells the seconds since ci.sh started, so a slow stage shows in CI's log.
stage() { printf '\n=== %s (at %d s) ===\n' "$1" "$SECONDS"; }

# What a stage needs, installed if missing: every stage works alone on a fresh machine
# (`bash ci.sh qemu`), and each check is quick when it is there.
need_targets() {
    local have t
    have=$(rustup target list --installed)
    for t in "${NOSTD_TARGETS[@]}"; do
        grep -qx "$t" <<<"$have" || rustup target add "$t"
    done
}
need_components() {
    local have c
    have=$(rustup component list --installed)
    for c in "$@"; do
        grep -q "^$c" <<<"$have" || rustup component add "$c"
    done
}
need_qemu() {
    if ! command -v qemu-system-arm >/dev/null || ! command -v qemu-system-riscv32 >/dev/null; then
        apt-get update -qq
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
            qemu-system-arm qemu-system-misc
    fi
}

setup() {
    stage setup
    need_targets
    need_components clippy rustfmt llvm-tools
    need_qemu
}

fmt() {
    stage fmt
    need_components rustfmt
    cargo fmt --all --check
    (cd firmware && cargo fmt --check)
    (cd fuzz && cargo fmt --check)
}

clippy() {
    stage clippy
    need_targets
    need_components clippy
    cargo clippy --workspace --all-targets --locked -- -D warnings
    local t
    for t in "${NOSTD_TARGETS[@]}"; do
        (cd firmware && cargo clippy --locked --release --features panic-check --target "$t" -- -D warnings)
    done
    (cd firmware && cargo clippy --locked --release --features fetch,panic-check,int8 \
        --target thumbv7em-none-eabihf -- -D warnings)
}

nostd() {
    stage nostd
    need_targets
    # -p, never --workspace: host crates must not unify std features into the core's deps.
    for t in "${NOSTD_TARGETS[@]}"; do
        cargo build --locked -p dcil-core --target "$t"
        cargo build --locked --release -p dcil-core --target "$t"
    done
    for t in "${NOSTD_TARGETS[@]}"; do
        cargo build --locked --release -p dcil-runtime --target "$t"
        cargo build --locked --release -p dcil-maze --target "$t"
        cargo build --locked --release -p dcil-quad --target "$t"
    done
    # No dependency of the core may switch on std or alloc.
    local leaks
    leaks=$(cargo tree --locked -p dcil-core --target thumbv7em-none-eabihf -e features,normal \
        --prefix none | grep -E 'feature "(std|alloc|use-std)"' | sort -u || true)
    if [ -n "$leaks" ]; then
        echo "dcil-core pulls std/alloc features:"; echo "$leaks"; exit 1
    fi
    echo "dcil-core: no std, no alloc in its dependency tree"
}

# In the release profile, as every later stage builds: the workspace is compiled once (the
# trainer's tests run SAC, which is slow unoptimised).
tests() {
    stage test
    cargo test --workspace --locked --release
}

# A one-node Slurm cluster on this machine (Debian's slurmctld, slurmd and munge; as root, as
# CI runs), its configuration, spool and pid files under target/slurm (SLURM_CONF: /etc/slurm is
# not touched). It runs a small sweep as a job array, kills one task, resubmits only that one,
# collects, and checks the rows equal a local sweep's. It stops the daemons it started, by their
# pid files. `docs/cluster.md`.
slurm_up() {
    local dir=$1 host
    if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
        apt-get update -qq
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
            slurmctld slurmd slurm-client munge
    fi
    host=$(hostname)
    # Only what this script made before is removed.
    [ -f "$dir/slurm.conf" ] && rm -rf "$dir"
    mkdir -p "$dir/spool/slurmd" "$dir/spool/slurmctld" "$dir/run"
    export SLURM_CONF="$dir/slurm.conf"
    cat > "$SLURM_CONF" <<CONF
ClusterName=dcil-ci
SlurmctldHost=$host
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
ReturnToService=2
SlurmctldPidFile=$dir/run/slurmctld.pid
SlurmdPidFile=$dir/run/slurmd.pid
SlurmdSpoolDir=$dir/spool/slurmd
StateSaveLocation=$dir/spool/slurmctld
SlurmUser=root
AuthType=auth/munge
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
NodeName=$host CPUs=$(nproc) RealMemory=8000 State=UNKNOWN
PartitionName=ci Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
    # The pid files of the daemons started here, for slurm_down.
    local started="$dir/run/started"
    : > "$started"
    # munge: the package's key; a munged already running (not ours) is used and left running.
    if [ ! -f /etc/munge/munge.key ]; then
        dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key 2>/dev/null
        chown munge:munge /etc/munge/munge.key; chmod 400 /etc/munge/munge.key
    fi
    mkdir -p /run/munge && chown munge:munge /run/munge
    if ! { [ -f /run/munge/munged.pid ] && kill -0 "$(cat /run/munge/munged.pid)" 2>/dev/null; }; then
        su -s /bin/sh munge -c /usr/sbin/munged
        echo /run/munge/munged.pid >> "$started"
    fi
    slurmctld -f "$SLURM_CONF"; echo "$dir/run/slurmctld.pid" >> "$started"
    slurmd -f "$SLURM_CONF"; echo "$dir/run/slurmd.pid" >> "$started"
    local i
    for i in $(seq 60); do
        sinfo -h -o %t 2>/dev/null | grep -q idle && break
        sleep 0.5
    done
    sinfo
}

# Stops the daemons slurm_up DIR started (DIR/run/started: their pid files), and waits for them.
slurm_down() {
    local started="$1/run/started" p pid
    [ -f "$started" ] || return 0
    while read -r p; do
        [ -f "$p" ] || continue
        pid=$(cat "$p")
        kill "$pid" 2>/dev/null || continue
        for _ in $(seq 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    done < "$started"
    rm -f "$started"
}

slurm() {
    stage slurm
    cargo build --release --locked -p dcil-tools
    local dir="$PWD/target/slurm" dcil="$HOST_OUT/release/dcil"
    # shellcheck disable=SC2064
    trap "slurm_down '$dir'" EXIT
    slurm_up "$dir"
    # The grid: 2 demos × 1 seed × 2 variants, 2,000 env steps each.
    local grid=(--demos 1..2 --seeds 1 --variants full,no-bonus --max-steps 2000 --eval-every 500 --quiet)
    "$dcil" sweep "${grid[@]}" --out "$dir/local" > /dev/null
    # A path with a space, quotes and `#` (a comment in an #SBATCH line): the script quotes it.
    local arr="$dir/an array's \"runs\" #1" job victim
    # One task at a time (%1), so the first is still running when it is killed.
    "$dcil" sweep "${grid[@]}" --out "$arr" --slurm --array-throttle 1 --mem 1G --time 00:10:00
    job=$(sbatch --parsable "$arr/slurm/sweep.sbatch")
    for i in $(seq 600); do
        victim=$(squeue -h -j "$job" -t R -o %K | head -n 1)
        [ -n "$victim" ] && break
        sleep 0.1
    done
    [ -n "$victim" ] || { echo "no array task started"; exit 1; }
    scancel --signal=KILL "${job}_${victim}"
    echo "killed array task $victim of job $job"
    while [ -n "$(squeue -h -j "$job")" ]; do sleep 0.5; done
    "$dcil" sweep "${grid[@]}" --out "$arr" --collect > /dev/null 2> "$dir/collect-1.txt"
    cat "$dir/collect-1.txt"
    grep -q "3 of 4 tasks recorded" "$dir/collect-1.txt" || { echo "expected 3 of 4 records"; exit 1; }
    # Resubmitted: an array of the killed task alone.
    "$dcil" sweep "${grid[@]}" --out "$arr" --slurm --mem 1G --time 00:10:00 | tee "$dir/resubmit.txt"
    grep -qF "1 of 4 tasks: --array=$victim)" "$dir/resubmit.txt" \
        || { echo "the resubmission should run task $victim alone"; exit 1; }
    sbatch --wait --parsable "$arr/slurm/sweep.sbatch" > /dev/null
    "$dcil" sweep "${grid[@]}" --out "$arr" --collect > /dev/null 2> "$dir/collect-2.txt"
    cat "$dir/collect-2.txt"
    grep -q "4 of 4 tasks recorded" "$dir/collect-2.txt" || { echo "expected 4 of 4 records"; exit 1; }
    # The rows equal the local sweep's, but for the wall times (columns 6, 8, 9).
    local cols=1-5,7,10-
    if diff <(cut -d, -f"$cols" "$dir/local/runs.csv") <(cut -d, -f"$cols" "$arr/runs.csv"); then
        echo "runs.csv through Slurm equals the local sweep's ($(($(wc -l < "$arr/runs.csv") - 1)) rows, wall times aside)"
    else
        echo "Slurm and local rows differ"; exit 1
    fi
    slurm_down "$dir"
    trap - EXIT
}


# The whole closed-loop maze run on three emulated boards: the Cortex-M4F (mps2-an386), the
# Cortex-M0 (microbit, soft-float) and RISC-V (virt, riscv32imac, soft-float), once with the
# committed f32 policy and once with its int8 form. On each, its events and action-trace hash
# must equal the host's (tests/expected/qemu/maze.trace and maze-int8.trace, checked on the host
# by the runtime tests), and the quadrotor's slalom image likewise (quad.trace, quad-int8.trace).
# The release builds link with a panic handler that references
# an undefined symbol, so they link only if no panic path is left.
QEMU_BOARDS=(
    "thumbv7em-none-eabihf|qemu-system-arm -M mps2-an386 -cpu cortex-m4"
    "thumbv6m-none-eabi|qemu-system-arm -M microbit"
    "riscv32imac-unknown-none-elf|qemu-system-riscv32 -M virt -bios none"
)
qemu() {
    stage qemu
    need_targets
    need_components llvm-tools
    need_qemu
    local size board target machine elf out passed=0 feature features want
    size="$(rustc --print sysroot)/lib/rustlib/$(rustc -vV | sed -n 's/host: //p')/bin/llvm-size"
    for board in "${QEMU_BOARDS[@]}"; do
        target=${board%%|*}; machine=${board#*|}
        # The committed policy's int8 form and the policy as trained (f32), last, so that the
        # controller-only image below is the f32 one.
        for feature in int8 f32; do
            features=panic-check want=tests/expected/qemu/maze.trace
            if [ "$feature" = int8 ]; then
                features=panic-check,int8 want=tests/expected/qemu/maze-int8.trace
            fi
            (cd firmware && cargo build --locked --release --features "$features" --target "$target")
            elf=$FW_OUT/$target/release/dcil-firmware
            out=$FW_OUT/qemu-$target-$feature.out
            # shellcheck disable=SC2086
            timeout 120 $machine -nographic -monitor none -serial none \
                -semihosting-config enable=on,target=native -icount shift=0 -kernel "$elf" > "$out"
            grep -E '^(event|ticks|skills reached|trace hash|pushed)' "$out" | diff - "$want"
            echo "$target $feature: firmware trace identical to the host's ($(grep '^trace hash' "$out"))"
            grep -E '^(forward pass|stack)' "$out"
            [ -x "$size" ] && "$size" "$elf"
            passed=$((passed + 1))
            # The quadrotor's slalom, the third environment, from the same build.
            want=tests/expected/qemu/quad.trace
            if [ "$feature" = int8 ]; then want=tests/expected/qemu/quad-int8.trace; fi
            out=$FW_OUT/qemu-$target-$feature-quad.out
            # shellcheck disable=SC2086
            timeout 120 $machine -nographic -monitor none -serial none \
                -semihosting-config enable=on,target=native -icount shift=0 \
                -kernel "$FW_OUT/$target/release/quad" > "$out"
            grep -E '^(event|ticks|skills reached|trace hash)' "$out" | diff - "$want"
            echo "$target $feature quad: firmware trace identical to the host's ($(grep '^trace hash' "$out"))"
            grep -E '^(forward pass|stack)' "$out"
            passed=$((passed + 1))
        done
        # The controller-only image (footprint) must run and exit 0 too.
        # shellcheck disable=SC2086
        timeout 60 $machine -nographic -monitor none -serial none \
            -semihosting-config enable=on,target=native \
            -kernel "$FW_OUT/$target/release/controller-only"
        [ -x "$size" ] && "$size" "$FW_OUT/$target/release/controller-only"
        passed=$((passed + 1))
    done
    echo "blobs embedded: f32 $(stat -c %s envs/maze/data/policy.dcil) bytes, int8 $(stat -c %s envs/maze/data/policy-int8.dcil) bytes (quad: $(stat -c %s envs/quad/data/policy.dcil), $(stat -c %s envs/quad/data/policy-int8.dcil))"
    echo "$passed passed, 0 failed"
}

# MuJoCo for the Fetch environment (feature `mujoco` of envs/fetch), fetched from PyPI and
# checked by sha256, nothing vendored: libmujoco 3.17.0 from the `mujoco` wheel (Apache-2.0)
# and the Fetch robot model and meshes from the `gymnasium-robotics` wheel (MIT). Both land in
# target/mujoco (lib/, assets/); `source target/mujoco/env.sh` sets what cargo and the tests
# need (docs/fetch.md).
MUJOCO_WHEEL=mujoco==3.17.0
MUJOCO_SHA=d66928d86a2d1b601bbaa4dc11db50214d17d5301bb8afd84721313b67ff0874
ROBOTICS_WHEEL=gymnasium-robotics==1.4.2
ROBOTICS_SHA=a1743530431cb377e6b3b956d284bc96436fc68bac1648ef205054c178e7dc4b
mujoco_setup() {
    stage mujoco
    local dir="$PWD/target/mujoco"
    local wheels="$dir/wheels"
    mkdir -p "$wheels" "$dir/lib" "$dir/assets"
    if [ ! -f "$dir/lib/libmujoco.so.3.17.0" ] || [ ! -f "$dir/assets/fetch/robot.xml" ]; then
        python3 -m pip download -q --no-deps --only-binary=:all: \
            --platform manylinux_2_28_x86_64 --python-version 3.11 -d "$wheels" "$MUJOCO_WHEEL"
        python3 -m pip download -q --no-deps --only-binary=:all: -d "$wheels" "$ROBOTICS_WHEEL"
        local mj rb
        mj=$(ls "$wheels"/mujoco-3.17.0-*.whl)
        rb=$(ls "$wheels"/gymnasium_robotics-1.4.2-*.whl)
        echo "$MUJOCO_SHA  $mj" | sha256sum -c --quiet
        echo "$ROBOTICS_SHA  $rb" | sha256sum -c --quiet
        python3 envs/fetch/extract_assets.py "$mj" "$rb" "$dir"
        ln -sf libmujoco.so.3.17.0 "$dir/lib/libmujoco.so"
    fi
    {
        echo "export MUJOCO_DYNAMIC_LINK_DIR=\"$dir/lib\""
        echo "export LD_LIBRARY_PATH=\"$dir/lib\${LD_LIBRARY_PATH:+:\$LD_LIBRARY_PATH}\""
        echo "export DCIL_FETCH_ASSETS=\"$dir/assets\""
    } > "$dir/env.sh"
    echo "MuJoCo 3.17.0 and the Fetch assets in $dir (sha256 checked)"
}

# The Fetch environment on MuJoCo (envs/fetch with feature `mujoco`).
fetch() {
    mujoco_setup
    stage fetch
    # shellcheck source=/dev/null
    source target/mujoco/env.sh
    cargo clippy --locked -p dcil-fetch -p dcil-tools --features dcil-fetch/train,dcil-tools/fetch \
        --all-targets -- -D warnings
    # Release: the trainer's tests (a short DCIL run, resume, the controller in the loop) run
    # SAC, which is slow unoptimised.
    cargo test --release --locked -p dcil-fetch --features train
    # The tool end to end: the expert's demonstration, a short run, its directory and figures.
    cargo build --release --locked -p dcil-tools --features fetch
    local run=target/ci-fetch-run
    "$HOST_OUT/release/dcil" train --env fetch --demo-seed 2 --max-steps 600 --eval-every 300 \
        --learning-starts 200 --batch-size 32 --out "$run" --force --quiet --json | tail -n 1 \
        | grep -q '"box_placed":false' || { echo "the Fetch run wrote no summary"; exit 1; }
    for f in policy.dcil demo.json metrics.csv summary.json fetch.png skills.png learning.svg; do
        [ -s "$run/$f" ] || { echo "the Fetch run wrote no $f"; exit 1; }
    done
    "$HOST_OUT/release/dcil" demo --env fetch --check "$run/demo.json"
    # The run's train-end measurement: from perturbed starts, with action noise.
    grep -q 'start perturbed' "$run/summary.json" || { echo "no robustness in the Fetch summary"; exit 1; }
    # The fingers' goal (issue 33): the same skills, a 7-value goal, its blob evaluated by the
    # tool; a goal space Fetch lacks is refused.
    local fingers=target/ci-fetch-fingers
    "$HOST_OUT/release/dcil" train --env fetch --goal fingers --demo-seed 2 --max-steps 400 \
        --eval-every 200 --learning-starts 200 --batch-size 32 --out "$fingers" --force --quiet \
        --json | tail -n 1 | grep -q '"skills_total":17' || { echo "the fingers' run"; exit 1; }
    "$HOST_OUT/release/dcil" inspect "$fingers/policy.dcil" > "$fingers.inspect"
    grep -q 'goal 7' "$fingers.inspect" || { echo "the fingers' blob has no 7-value goal"; exit 1; }
    "$HOST_OUT/release/dcil" eval "$fingers/policy.dcil" --json | grep -q '"skills_total":17' \
        || { echo "dcil eval did not chain the fingers' blob"; exit 1; }
    if "$HOST_OUT/release/dcil" train --env fetch --goal box --out "$fingers-box" 2> "$fingers.err"; then
        echo "--goal box was trained"; exit 1
    fi
    grep -q "gripper, fingers" "$fingers.err" || { cat "$fingers.err"; exit 1; }
    # dcil eval on the committed Fetch policy: the demonstration made again from the expert
    # seed its policy.toml names; the exact chain, then perturbed starts (seeded: twice the same).
    # Its chain reaches every goal, and (issue 33) the box is not at rest in the compartment
    # after the settle time: the task is not done.
    "$HOST_OUT/release/dcil" eval envs/fetch/data/policy.dcil --json \
        | grep -q '"chain_success":true.*"skills_reached":12.*"task":"after 2 s of the safe action, the box out of the compartment.*"task_done":false' \
        || { echo "the committed Fetch chain changed"; exit 1; }
    local a b
    a=$("$HOST_OUT/release/dcil" eval envs/fetch/data/policy-int8.dcil --start-perturb 1 --runs 3 --json)
    b=$("$HOST_OUT/release/dcil" eval envs/fetch/data/policy-int8.dcil --start-perturb 1 --runs 3 --json)
    [ "$a" = "$b" ] && grep -q '"start_perturb":1' <<< "$a" || { echo "perturbed Fetch runs: $a / $b"; exit 1; }
    # A Fetch blob away from its demonstration is refused, saying why.
    local alone=target/ci-fetch-alone
    mkdir -p "$alone" && cp envs/fetch/data/policy.dcil "$alone/"
    if "$HOST_OUT/release/dcil" eval "$alone/policy.dcil" 2> "$alone/err"; then
        echo "a Fetch blob without its demonstration was chained"; exit 1
    fi
    grep -q "no demo.json" "$alone/err" || { cat "$alone/err"; exit 1; }
    pil
}

# Processor in the loop (docs/firmware.md): the committed Fetch policy's chain on the emulated
# Cortex-M4F (firmware `fetch-pil`, f32 and int8), MuJoCo stepping the arm on the host, a frame
# each way over the UART per control period. Every MCU action, mode and event must equal the
# host controller's (the host side exits non-zero otherwise). Needs MuJoCo: run after `fetch`.
pil() {
    mujoco_setup
    stage pil
    need_targets
    need_qemu
    # shellcheck source=/dev/null
    source target/mujoco/env.sh
    cargo build --release --locked -p dcil-fetch --features train --example fetch_pil
    local feature
    for feature in "" ",int8"; do
        (cd firmware && cargo build --locked --release --features "fetch,panic-check$feature" \
            --bin fetch-pil --target thumbv7em-none-eabihf)
        timeout 600 "$HOST_OUT/release/examples/fetch_pil" \
            "$FW_OUT/thumbv7em-none-eabihf/release/fetch-pil" ${feature:+--int8}
    done
    # The check can fail: the int8 image against the host's f32 controller must differ.
    if timeout 600 "$HOST_OUT/release/examples/fetch_pil" \
        "$FW_OUT/thumbv7em-none-eabihf/release/fetch-pil" > /dev/null 2>&1; then
        echo "the PIL check did not see an int8 MCU against an f32 host"; exit 1
    fi
    echo "PIL: a mismatched MCU is caught"
}

# A bounded run of every fuzz target (cargo-fuzz, libFuzzer without sanitizer: stable Rust),
# seeded with the committed blob, demo and settings: any crash or hang fails CI.
FUZZ_TARGETS=(blob_loaders demo_files config_toml slurm_script)
fuzz() {
    stage fuzz
    command -v cargo-fuzz >/dev/null || cargo install --locked cargo-fuzz --version 0.13.2
    local seeds="$PWD/fuzz/target/seeds"
    mkdir -p "$seeds"/{blob_loaders,demo_files,config_toml,slurm_script}
    cp envs/maze/data/policy.dcil envs/maze/data/policy-int8.dcil "$seeds/blob_loaders/"
    cp tests/data/demos/rrt1.npy "$seeds/demo_files/"
    cp envs/maze/data/policy.toml "$seeds/config_toml/"
    printf 'debug\0374:00:00\0374G\037/opt/dcil\037/home/a b\037/data/my "runs" #1\0371..3' \
        > "$seeds/slurm_script/odd-paths"
    (cd fuzz && cargo fuzz build -s none)
    for t in "${FUZZ_TARGETS[@]}"; do
        (cd fuzz && cargo fuzz run -s none "$t" "$seeds/$t" -- -max_total_time="${FUZZ_SECONDS:-10}" -timeout=5 2>&1) \
            | grep -E '^Done|^SUMMARY|panicked|^==' || true
        # libFuzzer leaves an artifact for every crash or hang it finds.
        if compgen -G "fuzz/artifacts/$t/*" >/dev/null; then
            echo "fuzz target $t failed: $(ls fuzz/artifacts/$t)"; exit 1
        fi
    done
    echo "${#FUZZ_TARGETS[@]} passed, 0 failed"
}

docs() {
    stage docs
    RUSTDOCFLAGS="-D warnings" cargo doc --locked --no-deps -p dcil-core -p dcil-runtime -p dcil-maze -p dcil-quad
}

# The committed maze policy (envs/maze/data/policy.dcil and its int8 form policy-int8.dcil,
# embedded by the firmware and loaded by the host tests) and the settings that made it:
# `dcil train` at the defaults; the same for the quadrotor (envs/quad/data/). Then the host
# tests print the expected firmware traces if they changed (tests/expected/qemu/*.trace).
policy() {
    stage policy
    local run=target/committed-policy
    # `dcil train` at today's defaults (trained for robustness, issue 32); the QEMU traces in
    # tests/expected/ are its.
    cargo run --locked --release -p dcil-tools -- train --out "$run" --force --quiet
    cp "$run/policy.dcil" envs/maze/data/policy.dcil
    cp "$run/policy-int8.dcil" envs/maze/data/policy-int8.dcil
    cp "$run/config.toml" envs/maze/data/policy.toml
    cargo run --locked --release -p dcil-tools -- inspect envs/maze/data/policy.dcil | head -3
    # The quadrotor's committed policy: `dcil train --env quad` at its defaults.
    run=target/committed-quad
    cargo run --locked --release -p dcil-tools -- train --env quad --out "$run" --force --quiet
    cp "$run/policy.dcil" envs/quad/data/policy.dcil
    cp "$run/policy-int8.dcil" envs/quad/data/policy-int8.dcil
    cp "$run/config.toml" envs/quad/data/policy.toml
    cargo test --locked --release -p dcil-tests committed 2>&1 | grep -A20 'must be:' || true
}

case "${1:-all}" in
    setup) setup ;;
    fmt) fmt ;;
    clippy) clippy ;;
    nostd) nostd ;;
    test) tests ;;
    qemu) qemu ;;
    fetch) fetch ;;
    pil) pil ;;
    # MuJoCo and the Fetch assets alone (the Fetch quick start), without fetch's checks.
    mujoco) mujoco_setup ;;
    fuzz) fuzz ;;
    slurm) slurm ;;
    # A cluster for experiments: `bash ci.sh slurm-up DIR`, then SLURM_CONF=DIR/slurm.conf.
    slurm-up) slurm_up "$(realpath -m "${2:?slurm-up DIR}")" ;;
    slurm-down) slurm_down "$(realpath -m "${2:?slurm-down DIR}")" ;;
    docs) docs ;;
    policy) policy ;;
    all) setup; fmt; clippy; nostd; tests; slurm; qemu; fetch; fuzz; docs; stage "done" ;;
    *) echo "usage: ci.sh [all|setup|fmt|clippy|nostd|test|slurm|qemu|fetch|pil|fuzz|docs|policy|mujoco] | slurm-up DIR | slurm-down DIR"; exit 2 ;;
esac
