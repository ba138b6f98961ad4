//! Times, for the shapes SAC uses, the thin-shape path, `gemm` (the path it chooses: thin,
//! direct or blocked) and matrixmultiply's blocked kernel.
#![allow(clippy::unwrap_used, missing_docs)]
use dcil_train::nn::gemm::{MatMut, MatRef, blocked_gemm, gemm, small_gemm};
use std::time::Instant;

fn main() {
    // (m, k, n, a transposed?, b transposed?)
    let shapes = [
        ("fwd first  256x6  · (64x6)ᵀ", 256, 6, 64, false, true),
        ("fwd last   256x64 · (1x64)ᵀ", 256, 64, 1, false, true),
        ("dW last    (256x1)ᵀ · 256x64", 1, 256, 64, true, false),
        ("dW first   (256x64)ᵀ · 256x6", 64, 256, 6, true, false),
        ("dIn first  256x64 · 64x6", 256, 64, 6, false, false),
        ("dIn last   256x1 · 1x64", 256, 1, 64, false, false),
        ("fwd hidden 256x64 · (64x64)ᵀ", 256, 64, 64, false, true),
        ("dW hidden  (256x64)ᵀ · 256x64", 64, 256, 64, true, false),
        ("dIn hidden 256x64 · 64x64", 256, 64, 64, false, false),
        (
            "fwd hidden 256x256 · (256x256)ᵀ",
            256,
            256,
            256,
            false,
            true,
        ),
        (
            "dW hidden  (256x256)ᵀ · 256x256",
            256,
            256,
            256,
            true,
            false,
        ),
        ("dIn hidden 256x256 · 256x256", 256, 256, 256, false, false),
        (
            "fwd hidden 256x400 · (300x400)ᵀ",
            256,
            400,
            300,
            false,
            true,
        ),
        (
            "dW hidden  (256x300)ᵀ · 256x400",
            300,
            256,
            400,
            true,
            false,
        ),
    ];
    for (name, m, k, n, ta, tb) in shapes {
        let a: Vec<f32> = (0..m * k).map(|i| (i as f32).sin()).collect();
        let b: Vec<f32> = (0..k * n).map(|i| (i as f32).cos()).collect();
        let mut c = vec![0.0f32; m * n];
        let av = || {
            if ta {
                MatRef::row_major(&a, k, m).t()
            } else {
                MatRef::row_major(&a, m, k)
            }
        };
        let bv = || {
            if tb {
                MatRef::row_major(&b, n, k).t()
            } else {
                MatRef::row_major(&b, k, n)
            }
        };
        let reps = (2_000_000_000 / (m * k * n)).clamp(50, 20000);
        let t = Instant::now();
        for _ in 0..reps {
            small_gemm(1.0, av(), bv(), 0.0, MatMut::row_major(&mut c, m, n));
        }
        let ts = t.elapsed().as_secs_f64() / reps as f64 * 1e6;
        let t = Instant::now();
        for _ in 0..reps {
            blocked_gemm(1.0, av(), bv(), 0.0, MatMut::row_major(&mut c, m, n));
        }
        let tb_ = t.elapsed().as_secs_f64() / reps as f64 * 1e6;
        let t = Instant::now();
        for _ in 0..reps {
            gemm(1.0, av(), bv(), 0.0, MatMut::row_major(&mut c, m, n));
        }
        let tg = t.elapsed().as_secs_f64() / reps as f64 * 1e6;
        println!("{name:34} small {ts:8.2} us  gemm {tg:8.2} us  blocked {tb_:8.2} us");
    }
}
