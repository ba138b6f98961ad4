//! Env steps per second of the Fetch scene (20 × 2 ms per action), random actions, one thread:
//! `source target/mujoco/env.sh && cargo run --release -p dcil-fetch --features mujoco --example fetch_speed`.
#![allow(clippy::unwrap_used, missing_docs)]

use dcil_fetch::layout::ACTION;
use dcil_fetch::sim::{FetchSim, assets_dir};

fn main() {
    let t = std::time::Instant::now();
    let mut sim = FetchSim::load(&assets_dir().unwrap()).unwrap();
    let load = t.elapsed().as_secs_f64();
    let start = sim.save();
    let mut x = 0x2545_F491_4F6C_DD1Du64;
    let mut rates = Vec::new();
    for _ in 0..5 {
        sim.restore(&start).unwrap();
        let t = std::time::Instant::now();
        for _ in 0..500 {
            let a: [f32; ACTION] = std::array::from_fn(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                (x >> 40) as f32 / (1u64 << 23) as f32 - 1.0
            });
            sim.step(&a);
            std::hint::black_box(sim.observe());
        }
        rates.push(500.0 / t.elapsed().as_secs_f64());
    }
    rates.sort_by(f64::total_cmp);
    println!(
        "model load {load:.3} s; env steps/s (500 steps, median of 5): {:.0} (min {:.0}, max {:.0})",
        rates[2], rates[0], rates[4]
    );
}
