#!/usr/bin/env bash
# dcil's checks, cheapest first. `bash ci.sh all` is what CI runs (through .ci/run);
# `bash ci.sh STAGE` runs one stage: setup fmt clippy nostd test docs.
set -euo pipefail
cd "$(dirname "$0")"

NOSTD_TARGETS=(thumbv7em-none-eabihf thumbv6m-none-eabi riscv32imac-unknown-none-elf)

stage() { printf '\n=== %s ===\n' "$1"; }

setup() {
    stage setup
    local have
    have=$(rustup target list --installed)
    for t in "${NOSTD_TARGETS[@]}"; do
        grep -qx "$t" <<<"$have" || rustup target add "$t"
    done
    rustup component list --installed | grep -q '^clippy' || rustup component add clippy
    rustup component list --installed | grep -q '^rustfmt' || rustup component add rustfmt
}

fmt() {
    stage fmt
    cargo fmt --all --check
}

clippy() {
    stage clippy
    cargo clippy --workspace --all-targets --locked -- -D warnings
}

nostd() {
    stage nostd
    # -p, never --workspace: host crates must not unify std features into the core's deps.
    for t in "${NOSTD_TARGETS[@]}"; do
        cargo build --locked -p dcil-core --target "$t"
        cargo build --locked --release -p dcil-core --target "$t"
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

tests() {
    stage test
    cargo test --workspace --locked
}

docs() {
    stage docs
    RUSTDOCFLAGS="-D warnings" cargo doc --locked --no-deps -p dcil-core
}

case "${1:-all}" in
    setup) setup ;;
    fmt) fmt ;;
    clippy) clippy ;;
    nostd) nostd ;;
    test) tests ;;
    docs) docs ;;
    all) setup; fmt; clippy; nostd; tests; docs ;;
    *) echo "usage: ci.sh [all|setup|fmt|clippy|nostd|test|docs]"; exit 2 ;;
esac
