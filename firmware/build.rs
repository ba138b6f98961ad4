//! The board of each target: its memory map (`memory.x` for cortex-m-rt, from the board's file)
//! and `cfg(board = "…")` for the board's instruction counter.
use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    let target = env::var("TARGET").unwrap_or_default();
    let (board, memory) = match target.as_str() {
        "thumbv6m-none-eabi" => ("microbit", "memory-microbit.x"),
        "riscv32imac-unknown-none-elf" => ("riscv_virt", "memory-riscv-virt.x"),
        // The Fetch image needs a bigger part (memory-mps2-an386-fetch.x says which).
        _ if env::var_os("CARGO_FEATURE_FETCH").is_some() => {
            ("mps2_an386", "memory-mps2-an386-fetch.x")
        }
        _ => ("mps2_an386", "memory-mps2-an386.x"),
    };
    fs::copy(memory, out.join("memory.x")).expect("the board's memory file is readable");
    println!("cargo:rustc-link-search={}", out.display());
    println!(
        "cargo::rustc-check-cfg=cfg(board, values(\"mps2_an386\", \"microbit\", \"riscv_virt\"))"
    );
    println!("cargo:rustc-cfg=board=\"{board}\"");
    println!("cargo:rerun-if-changed=memory-mps2-an386.x");
    println!("cargo:rerun-if-changed=memory-mps2-an386-fetch.x");
    println!("cargo:rerun-if-changed=memory-microbit.x");
    println!("cargo:rerun-if-changed=memory-riscv-virt.x");
    println!("cargo:rerun-if-changed=../tests/data/policies/maze.dcil");
}
