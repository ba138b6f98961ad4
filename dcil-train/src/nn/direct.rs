//! A packing-free kernel for the products of the networks here: `C ← A·B` or `C ← A·B + C`
//! with C row-major, A at any strides (its entries are broadcast) and B's rows contiguous
//! (streamed into vector registers).
//!
//! The contract is matrixmultiply's bits: every entry of C is the same chain of fused
//! multiply-adds over k, from zero, in blocks of matrixmultiply's `KC`, added to C as its FMA
//! kernels add it (`C + acc` once per block, the first block overwriting C when `β = 0`). So
//! on a machine with AVX-512F, or with AVX2 and FMA, this gives exactly `blocked_gemm`'s
//! result, and choosing it changes no trained number; elsewhere [`gemm`] returns `false` and
//! the caller uses matrixmultiply. What it saves is the packing of both operands on every call: half of
//! matrixmultiply's time at the [64, 64] networks' sizes
//! (`cargo run --release -p dcil-train --example gemm_shapes`).
#![allow(unsafe_code)]

/// matrixmultiply's `archparam::S_KC`: the depth of one block of k.
const KC: usize = 256;

/// A row-major output view: `rows × cols`, row stride `rs`.
pub(super) struct Out<'a> {
    pub data: &'a mut [f32],
    pub rows: usize,
    pub cols: usize,
    pub rs: usize,
}

/// A read view: element (r, c) at `r·rs + c·cs`.
#[derive(Clone, Copy)]
pub(super) struct In<'a> {
    pub data: &'a [f32],
    pub rs: usize,
    pub cs: usize,
}

/// Whether this machine runs the kernel (AVX-512F, or AVX2 with FMA): callers ask before
/// preparing operands.
pub(super) fn available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx512f")
            || (std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma"))
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// What the products are added to, and what is done to the sums.
#[derive(Clone, Copy)]
pub(super) struct Ends<'a> {
    /// What C's first block of k adds its products to.
    pub start: Start<'a>,
    /// ReLU (`x > 0 ? x : +0`) on every entry after the last block.
    pub relu: bool,
}

/// What the first block of k is added to.
#[derive(Clone, Copy)]
pub(super) enum Start<'a> {
    /// Nothing: `C ← A·B`.
    Zero,
    /// C's contents: `C ← A·B + C`.
    C,
    /// A row of `c.cols` values, under every row: `C ← A·B + 1·biasᵀ`, the bits of C
    /// holding the bias rows before `C ← A·B + C`.
    Bias(&'a [f32]),
}

impl Ends<'_> {
    pub(super) fn plain(accumulate: bool) -> Self {
        Ends {
            start: if accumulate { Start::C } else { Start::Zero },
            relu: false,
        }
    }
}

/// `C ← A·B` started and ended as `ends` says, `A` being `c.rows × k` and `B` being
/// `k × c.cols` with `b.cs == 1`. The views' spans must lie inside their buffers and a bias
/// must have `c.cols` values (the caller checked them). Returns `false`, touching nothing,
/// when this machine has neither AVX-512F nor AVX2 with FMA.
pub(super) fn gemm(a: In<'_>, b: In<'_>, k: usize, ends: Ends<'_>, c: Out<'_>) -> bool {
    debug_assert_eq!(b.cs, 1);
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has AVX-512F (checked just above); every index the kernel forms
            // lies inside the views' spans, which the caller checked against the buffers.
            unsafe { avx512::gemm(a, b, k, ends, c) };
            return true;
        }
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            // SAFETY: the CPU has AVX2 and FMA (checked just above); indices as above.
            unsafe { avx2::gemm(a, b, k, ends, c) };
            return true;
        }
    }
    let _ = (a, b, k, ends, c);
    false
}

/// What the tiles of one block of C share: the operands, the depths `k0..k1`, what the block
/// adds to and whether ReLU follows, C's pointer and row stride, and the columns `j0..j0 + w`.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
struct Block<'a> {
    a: In<'a>,
    b: In<'a>,
    k0: usize,
    k1: usize,
    /// What this block adds to: the start for the first block, C after it.
    base: Start<'a>,
    /// ReLU after this block (the last one).
    relu: bool,
    cp: *mut f32,
    crs: usize,
    j0: usize,
    w: usize,
}

/// Walks C in blocks of at most `cols` columns, `rows` rows and [`KC`] depths, and hands each
/// to `tile` with its first row and its number of rows.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn blocks(
    a: In<'_>,
    b: In<'_>,
    k: usize,
    ends: Ends<'_>,
    c: Out<'_>,
    (cols, rows): (usize, usize),
    mut tile: impl FnMut(Block<'_>, usize, usize),
) {
    let (m, n) = (c.rows, c.cols);
    let (cp, crs) = (c.data.as_mut_ptr(), c.rs);
    let mut j0 = 0;
    while j0 < n {
        let w = (n - j0).min(cols);
        let mut r0 = 0;
        while r0 < m {
            let h = (m - r0).min(rows);
            let mut k0 = 0;
            while k0 < k {
                let k1 = (k0 + KC).min(k);
                let blk = Block {
                    a,
                    b,
                    k0,
                    k1,
                    base: if k0 == 0 { ends.start } else { Start::C },
                    relu: ends.relu && k1 == k,
                    cp,
                    crs,
                    j0,
                    w,
                };
                tile(blk, r0, h);
                k0 = k1;
            }
            r0 += h;
        }
        j0 += w;
    }
}

#[cfg(target_arch = "x86_64")]
mod avx512 {
    use super::{Block, Ends, In, Out, Start, blocks};
    use std::arch::x86_64::*;

    /// Columns of one tile: four 16-lane vectors.
    const W: usize = 64;

    /// C in tiles of up to 4 rows × 64 columns: 16 accumulators in registers, the last
    /// vector of a row masked when the width is not a multiple of 16.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn gemm(a: In<'_>, b: In<'_>, k: usize, ends: Ends<'_>, c: Out<'_>) {
        blocks(a, b, k, ends, c, (W, 4), |blk, r0, rows| {
            // SAFETY (all calls): as for this function.
            unsafe {
                match (blk.w.div_ceil(16), rows) {
                    (4, 4) => tile::<4, 4>(blk, r0),
                    (4, _) => single_rows::<4>(blk, r0, rows),
                    (3, 4) => tile::<4, 3>(blk, r0),
                    (3, _) => single_rows::<3>(blk, r0, rows),
                    (2, 4) => tile::<4, 2>(blk, r0),
                    (2, _) => single_rows::<2>(blk, r0, rows),
                    (_, 4) => tile::<4, 1>(blk, r0),
                    (_, _) => single_rows::<1>(blk, r0, rows),
                }
            }
        });
    }

    /// Fewer than four rows: one row at a time.
    #[target_feature(enable = "avx512f")]
    unsafe fn single_rows<const V: usize>(blk: Block<'_>, r0: usize, rows: usize) {
        for r in r0..r0 + rows {
            // SAFETY: as for `gemm`.
            unsafe { tile::<1, V>(blk, r) };
        }
    }

    /// Rows `r0..r0 + R` of the block (`16·(V − 1) < w ≤ 16·V`): `acc = Σ a·b` as one FMA
    /// chain from zero per entry, then `C ← base + acc`, and ReLU if this is the last block.
    #[target_feature(enable = "avx512f")]
    #[inline]
    unsafe fn tile<const R: usize, const V: usize>(blk: Block<'_>, r0: usize) {
        let Block {
            a,
            b,
            k0,
            k1,
            base,
            relu,
            cp,
            crs,
            j0,
            w,
        } = blk;
        let tail = w - 16 * (V - 1);
        let last: __mmask16 = if tail >= 16 {
            0xFFFF
        } else {
            (1u16 << tail) - 1
        };
        let mask = |v: usize| if v + 1 == V { last } else { 0xFFFF };
        let ap = a.data.as_ptr();
        let bp = b.data.as_ptr();
        let mut acc = [[_mm512_setzero_ps(); V]; R];
        // SAFETY (the block): indices inside the checked spans; masked lanes are not read.
        unsafe {
            for p in k0..k1 {
                let brow = bp.add(p * b.rs + j0);
                let mut bv = [_mm512_setzero_ps(); V];
                for (v, x) in bv.iter_mut().enumerate() {
                    *x = _mm512_maskz_loadu_ps(mask(v), brow.add(16 * v));
                }
                for (rr, acc_r) in acc.iter_mut().enumerate() {
                    let av = _mm512_set1_ps(*ap.add((r0 + rr) * a.rs + p * a.cs));
                    for (s, x) in acc_r.iter_mut().zip(&bv) {
                        *s = _mm512_fmadd_ps(av, *x, *s);
                    }
                }
            }
            for (rr, acc_r) in acc.iter().enumerate() {
                let crow = cp.add((r0 + rr) * crs + j0);
                for (v, s) in acc_r.iter().enumerate() {
                    let at = crow.add(16 * v);
                    let mut out = match base {
                        Start::Zero => *s,
                        Start::C => _mm512_add_ps(_mm512_maskz_loadu_ps(mask(v), at), *s),
                        Start::Bias(bias) => {
                            let from = bias.as_ptr().add(j0 + 16 * v);
                            _mm512_add_ps(_mm512_maskz_loadu_ps(mask(v), from), *s)
                        }
                    };
                    if relu {
                        out = _mm512_max_ps(out, _mm512_setzero_ps());
                    }
                    _mm512_mask_storeu_ps(at, mask(v), out);
                }
            }
        }
    }
}

/// The same kernel on AVX2 with FMA (16 registers of 8 lanes): tiles of up to 4 rows × 24
/// columns, 12 accumulators, the last vector of a row masked when the width is not a multiple
/// of 8. Each entry's FMA chain is the AVX-512 kernel's, so its bits are too.
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{Block, Ends, In, Out, Start, blocks};
    use std::arch::x86_64::*;

    /// Columns of one tile: two 8-lane vectors.
    const W: usize = 16;
    /// Rows of one tile: with W, 12 accumulators, 2 rows of B and a broadcast in the 16
    /// registers, enough FMAs in flight to cover their latency.
    const R: usize = 6;

    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn gemm(a: In<'_>, b: In<'_>, k: usize, ends: Ends<'_>, c: Out<'_>) {
        blocks(a, b, k, ends, c, (W, R), |blk, r0, rows| {
            // SAFETY (all calls): as for this function.
            unsafe {
                match (blk.w.div_ceil(8), blk.w % 8 == 0) {
                    (2, true) => rows_tile::<2, false>(blk, r0, rows),
                    (2, false) => rows_tile::<2, true>(blk, r0, rows),
                    (_, true) => rows_tile::<1, false>(blk, r0, rows),
                    (_, false) => rows_tile::<1, true>(blk, r0, rows),
                }
            }
        });
    }

    /// A tile of `rows` (1 to R) rows: the last rows of C get a tile of their own height
    /// (one row at a time would leave too few FMAs in flight).
    #[target_feature(enable = "avx2,fma")]
    unsafe fn rows_tile<const V: usize, const MASKED: bool>(
        blk: Block<'_>,
        r0: usize,
        rows: usize,
    ) {
        // SAFETY (all calls): as for `gemm`.
        unsafe {
            match rows {
                6 => tile::<6, V, MASKED>(blk, r0),
                5 => tile::<5, V, MASKED>(blk, r0),
                4 => tile::<4, V, MASKED>(blk, r0),
                3 => tile::<3, V, MASKED>(blk, r0),
                2 => tile::<2, V, MASKED>(blk, r0),
                _ => tile::<1, V, MASKED>(blk, r0),
            }
        }
    }

    /// The lanes below `n` (at most 8) set, for `maskload`/`maskstore`.
    #[target_feature(enable = "avx2")]
    fn lanes(n: usize) -> __m256i {
        let n = n as i32;
        _mm256_cmpgt_epi32(
            _mm256_set1_epi32(n),
            _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7),
        )
    }

    /// Rows `r0..r0 + ROWS` of the block (`8·(V − 1) < w ≤ 8·V`): `acc = Σ a·b` as one FMA
    /// chain from zero per entry, then `C ← base + acc`, and ReLU if this is the last block. `MASKED`: the
    /// last vector may be partial (masked loads and stores, slower on some CPUs).
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    unsafe fn tile<const ROWS: usize, const V: usize, const MASKED: bool>(
        blk: Block<'_>,
        r0: usize,
    ) {
        let Block {
            a,
            b,
            k0,
            k1,
            base,
            relu,
            cp,
            crs,
            j0,
            w,
        } = blk;
        let tail = w - 8 * (V - 1);
        let last = lanes(tail);
        let all = !MASKED || tail == 8;
        let ap = a.data.as_ptr();
        let bp = b.data.as_ptr();
        let mut acc = [[_mm256_setzero_ps(); V]; ROWS];
        // SAFETY (the block): indices inside the checked spans; masked lanes are not read or
        // written.
        unsafe {
            let load = |at: *const f32, v: usize| {
                if v + 1 < V || all {
                    _mm256_loadu_ps(at)
                } else {
                    _mm256_maskload_ps(at, last)
                }
            };
            for p in k0..k1 {
                let brow = bp.add(p * b.rs + j0);
                let mut bv = [_mm256_setzero_ps(); V];
                for (v, x) in bv.iter_mut().enumerate() {
                    *x = load(brow.add(8 * v), v);
                }
                for (rr, acc_r) in acc.iter_mut().enumerate() {
                    let av = _mm256_set1_ps(*ap.add((r0 + rr) * a.rs + p * a.cs));
                    for (s, x) in acc_r.iter_mut().zip(&bv) {
                        *s = _mm256_fmadd_ps(av, *x, *s);
                    }
                }
            }
            for (rr, acc_r) in acc.iter().enumerate() {
                let crow = cp.add((r0 + rr) * crs + j0);
                for (v, s) in acc_r.iter().enumerate() {
                    let at = crow.add(8 * v);
                    let mut out = match base {
                        Start::Zero => *s,
                        Start::C => _mm256_add_ps(load(at, v), *s),
                        Start::Bias(bias) => {
                            _mm256_add_ps(load(bias.as_ptr().add(j0 + 8 * v), v), *s)
                        }
                    };
                    if relu {
                        // `max(x, 0)` is `x` if `x > 0`, else the second operand, +0.
                        out = _mm256_max_ps(out, _mm256_setzero_ps());
                    }
                    if v + 1 < V || all {
                        _mm256_storeu_ps(at, out);
                    } else {
                        _mm256_maskstore_ps(at, last, out);
                    }
                }
            }
        }
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::{Ends, In, Out, Start};
    use crate::nn::gemm::{MatMut, MatRef, blocked_gemm};

    /// Each kernel this machine has, called directly (so an AVX-512 machine tests the AVX2
    /// kernel too), gives matrixmultiply's bits, over masked tails, partial row tiles and
    /// depths past one block.
    #[test]
    fn every_kernel_gives_matrixmultiplys_bits() {
        type Kernel = unsafe fn(In<'_>, In<'_>, usize, Ends<'_>, Out<'_>);
        let mut kernels: Vec<(&str, Kernel)> = Vec::new();
        if std::is_x86_feature_detected!("avx512f") {
            kernels.push(("avx512", super::avx512::gemm));
        }
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            kernels.push(("avx2", super::avx2::gemm));
        }
        for (m, k, n) in [
            (256, 64, 64),
            (9, 6, 64),
            (7, 300, 70),
            (5, 513, 33),
            (3, 9, 17),
        ] {
            let a: Vec<f32> = (0..m * k).map(|i| (i as f32 * 0.37).sin()).collect();
            let b: Vec<f32> = (0..k * n).map(|i| (i as f32 * 0.11).cos() * 3.0).collect();
            let start: Vec<f32> = (0..m * n).map(|i| (i as f32 * 0.7).sin()).collect();
            for accumulate in [false, true] {
                let mut want = start.clone();
                let beta = if accumulate { 1.0 } else { 0.0 };
                blocked_gemm(
                    1.0,
                    MatRef::row_major(&a, m, k),
                    MatRef::row_major(&b, k, n),
                    beta,
                    MatMut::row_major(&mut want, m, n),
                );
                for (name, kernel) in &kernels {
                    let mut got = start.clone();
                    let ain = In {
                        data: &a,
                        rs: k,
                        cs: 1,
                    };
                    let bin = In {
                        data: &b,
                        rs: n,
                        cs: 1,
                    };
                    let out = Out {
                        data: &mut got,
                        rows: m,
                        cols: n,
                        rs: n,
                    };
                    // SAFETY: the CPU has the kernel's features (checked above); the views
                    // cover their buffers exactly.
                    unsafe { kernel(ain, bin, k, Ends::plain(accumulate), out) };
                    let same = got
                        .iter()
                        .zip(&want)
                        .all(|(x, y)| x.to_bits() == y.to_bits());
                    assert!(same, "{name} {m}x{k}x{n} accumulate={accumulate}");
                }
            }
            // A bias under every row and ReLU after: the bits of bias rows, `C ← A·B + C`
            // and ReLU one after the other.
            let bias: Vec<f32> = (0..n).map(|j| (j as f32 * 0.9).sin() * 40.0).collect();
            let mut want: Vec<f32> = (0..m * n).map(|i| bias[i % n]).collect();
            blocked_gemm(
                1.0,
                MatRef::row_major(&a, m, k),
                MatRef::row_major(&b, k, n),
                1.0,
                MatMut::row_major(&mut want, m, n),
            );
            dcil_core::nn::activation::relu_in_place(&mut want);
            assert!(want.contains(&0.0) && want.iter().any(|v| *v > 0.0));
            for (name, kernel) in &kernels {
                let mut got = vec![f32::NAN; m * n];
                let ain = In {
                    data: &a,
                    rs: k,
                    cs: 1,
                };
                let bin = In {
                    data: &b,
                    rs: n,
                    cs: 1,
                };
                let out = Out {
                    data: &mut got,
                    rows: m,
                    cols: n,
                    rs: n,
                };
                let ends = Ends {
                    start: Start::Bias(&bias),
                    relu: true,
                };
                // SAFETY: as above; the bias has n values.
                unsafe { kernel(ain, bin, k, ends, out) };
                let same = got
                    .iter()
                    .zip(&want)
                    .all(|(x, y)| x.to_bits() == y.to_bits());
                assert!(same, "{name} {m}x{k}x{n} bias and ReLU");
            }
        }
    }
}
