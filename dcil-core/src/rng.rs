//! Seeded random draws from a generator passed in (rand_core), with libm's transcendental
//! functions: the same seed gives the same bits on the host and on a microcontroller. The
//! trainer draws with these (`dcil_train::rng`), and so does the runtime's degraded sensor for
//! simulation in the loop (`dcil_runtime::sil::Degraded`).

use rand_core::Rng;

/// Uniform in [0, 1) with 24 random bits (exact in f32).
pub fn uniform_f32(rng: &mut impl Rng) -> f32 {
    (rng.next_u32() >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
}

/// Uniform integer in `0..n` (`n > 0`), by Lemire's multiply-shift (bias below 2⁻³²·n).
pub fn below(rng: &mut impl Rng, n: usize) -> usize {
    ((rng.next_u64() as u128 * n as u128) >> 64) as usize
}

/// Fills `out` with standard normal draws (Box–Muller on two uniforms per pair).
pub fn fill_normal(rng: &mut impl Rng, out: &mut [f32]) {
    let mut pairs = out.chunks_exact_mut(2);
    for p in &mut pairs {
        let (a, b) = box_muller(rng);
        if let [x, y] = p {
            (*x, *y) = (a, b);
        }
    }
    if let [last] = pairs.into_remainder() {
        *last = box_muller(rng).0;
    }
}

fn box_muller(rng: &mut impl Rng) -> (f32, f32) {
    // 1 − u lies in (0, 1], so the log is finite.
    let u1 = 1.0 - uniform_f32(rng);
    let u2 = uniform_f32(rng);
    let r = libm::sqrtf(-2.0 * libm::logf(u1));
    let t = 2.0 * core::f32::consts::PI * u2;
    (r * libm::cosf(t), r * libm::sinf(t))
}

#[cfg(test)]
#[allow(clippy::indexing_slicing, reason = "test code")]
mod tests {
    extern crate std;
    use std::vec;

    use super::*;
    use rand_core::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn normal_moments() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let mut v = vec![0.0; 100_001];
        fill_normal(&mut rng, &mut v);
        let n = v.len() as f64;
        let mean = v.iter().map(|x| *x as f64).sum::<f64>() / n;
        let var = v.iter().map(|x| (*x as f64 - mean).powi(2)).sum::<f64>() / n;
        assert!(
            mean.abs() < 0.01 && (var - 1.0).abs() < 0.02,
            "{mean} {var}"
        );
        assert!(v.iter().all(|x| x.is_finite()));
    }

    #[test]
    fn below_stays_in_range_and_covers_it() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
        let mut seen = [0u32; 7];
        for _ in 0..7000 {
            seen[below(&mut rng, 7)] += 1;
        }
        assert!(seen.iter().all(|c| *c > 800), "{seen:?}");
    }
}
