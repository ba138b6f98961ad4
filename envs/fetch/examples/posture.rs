#![allow(clippy::unwrap_used, missing_docs)]
fn main() {
    let mut sim = dcil_fetch::sim::FetchSim::load(&dcil_fetch::sim::assets_dir().unwrap()).unwrap();
    let a: Vec<f64> = std::env::args()
        .skip(1)
        .map(|s| s.parse().unwrap())
        .collect();
    let n = (a[3] * a[3] + a[4] * a[4]).sqrt();
    let mut x = 0x9E3779B97F4A7C15u64;
    let mut best = (f64::NEG_INFINITY, [0.0; 7]);
    for _ in 0..300 {
        let q0: [f64; 7] = std::array::from_fn(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            ((x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) * 1.5
        });
        let (q, r, m) = dcil_fetch::expert::posture(
            &mut sim,
            q0,
            [a[0], a[1], a[2]],
            [a[3] / n, a[4] / n, 0.0],
        )
        .unwrap();
        let score = m - 0.5 * q[6].abs() - 0.2 * q[2].abs() - 0.2 * q[4].abs();
        if r < 1e-4 && score > best.0 {
            best = (score, q);
        }
    }
    println!(
        "{:?} score {}",
        best.1.map(|v| (v * 1e4).round() / 1e4),
        best.0
    );
}
