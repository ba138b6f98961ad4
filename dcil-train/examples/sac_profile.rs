//! Runs SAC updates in a loop for profiling: `cargo run --release --example sac_profile -- 64 3000`.
#![allow(clippy::unwrap_used, missing_docs)]
use dcil_train::sac::{Batch, Sac, SacConfig};
use rand_core::SeedableRng;

fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let (h, steps) = (
        args.first().copied().unwrap_or(64),
        args.get(1).copied().unwrap_or(2000),
    );
    let cfg = SacConfig {
        batch_size: 256,
        critic_hidden: vec![h, h],
        ..SacConfig::sb3()
    };
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
    let mut sac = Sac::new(cfg, 5, 1, [h, h], &mut rng);
    let mut b = Batch::new(256, 5, 1);
    b.n = 256;
    for (i, v) in b.obs.iter_mut().enumerate() {
        *v = (i as f32).sin();
    }
    for (i, v) in b.next_obs.iter_mut().enumerate() {
        *v = (i as f32).cos();
    }
    let t = std::time::Instant::now();
    for _ in 0..steps {
        sac.update(&b, &mut rng);
    }
    println!("{:.0} steps/s", steps as f64 / t.elapsed().as_secs_f64());
}
