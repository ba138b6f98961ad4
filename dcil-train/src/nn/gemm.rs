//! A checked, safe front for matrixmultiply's `sgemm`.
//!
//! Views carry their strides, so `A·Bᵀ`, `Aᵀ·B` and friends are plain calls on row-major
//! buffers, with no transposing copies.
#![allow(unsafe_code)]

/// A read-only strided matrix view: element (r, c) is `data[r·rs + c·cs]`.
#[derive(Debug, Clone, Copy)]
pub struct MatRef<'a> {
    data: &'a [f32],
    rows: usize,
    cols: usize,
    rs: usize,
    cs: usize,
}

/// A mutable strided matrix view (strides must not alias).
#[derive(Debug)]
pub struct MatMut<'a> {
    data: &'a mut [f32],
    rows: usize,
    cols: usize,
    rs: usize,
    cs: usize,
}

fn span(rows: usize, cols: usize, rs: usize, cs: usize) -> usize {
    if rows == 0 || cols == 0 {
        0
    } else {
        (rows - 1) * rs + (cols - 1) * cs + 1
    }
}

impl<'a> MatRef<'a> {
    /// A `rows × cols` row-major view of the start of `data`.
    pub fn row_major(data: &'a [f32], rows: usize, cols: usize) -> Self {
        let m = Self {
            data,
            rows,
            cols,
            rs: cols,
            cs: 1,
        };
        assert!(
            span(rows, cols, cols, 1) <= data.len(),
            "matrix view exceeds its buffer"
        );
        m
    }

    /// A general strided view of `data`: element (r, c) at `r·rs + c·cs`.
    pub fn strided(data: &'a [f32], rows: usize, cols: usize, rs: usize, cs: usize) -> Self {
        assert!(
            span(rows, cols, rs, cs) <= data.len(),
            "matrix view exceeds its buffer"
        );
        Self {
            data,
            rows,
            cols,
            rs,
            cs,
        }
    }

    /// The transposed view (no copy).
    pub fn t(self) -> Self {
        Self {
            data: self.data,
            rows: self.cols,
            cols: self.rows,
            rs: self.cs,
            cs: self.rs,
        }
    }
}

impl<'a> MatMut<'a> {
    /// The same view, borrowed for a shorter while.
    pub fn reborrow(&mut self) -> MatMut<'_> {
        MatMut {
            data: &mut *self.data,
            rows: self.rows,
            cols: self.cols,
            rs: self.rs,
            cs: self.cs,
        }
    }

    /// A `rows × cols` row-major view of the start of `data`.
    pub fn row_major(data: &'a mut [f32], rows: usize, cols: usize) -> Self {
        assert!(
            span(rows, cols, cols, 1) <= data.len(),
            "matrix view exceeds its buffer"
        );
        Self {
            data,
            rows,
            cols,
            rs: cols,
            cs: 1,
        }
    }
}

/// `C ← α·A·B + β·C`. With `β = 0`, C's old contents are ignored (NaN included).
pub fn gemm(alpha: f32, a: MatRef<'_>, b: MatRef<'_>, beta: f32, mut c: MatMut<'_>) {
    assert_eq!(a.cols, b.rows, "gemm: inner dimensions differ");
    assert_eq!(
        (c.rows, c.cols),
        (a.rows, b.cols),
        "gemm: output shape differs"
    );
    let (m, k, n) = (a.rows, a.cols, b.cols);
    if m == 0 || n == 0 {
        return;
    }
    if k == 0 {
        for r in 0..m {
            for col in 0..n {
                let v = &mut c.data[r * c.rs + col * c.cs];
                *v = if beta == 0.0 { 0.0 } else { beta * *v };
            }
        }
        return;
    }
    if is_thin(&a, &b, &c) {
        small_gemm(alpha, a, b, beta, c);
        return;
    }
    if alpha == 1.0
        && (beta == 0.0 || beta == 1.0)
        && direct(a, b, super::direct::Ends::plain(beta == 1.0), &mut c)
    {
        return;
    }
    blocked_gemm(alpha, a, b, beta, c);
}

/// The direct kernel where it runs and pays (a non-empty product that is not thin, a row-major
/// C of at most [`DIRECT_MAX_COLS`] columns, a CPU with its instructions); `false`, touching
/// nothing, elsewhere.
fn direct(a: MatRef<'_>, b: MatRef<'_>, ends: super::direct::Ends<'_>, c: &mut MatMut<'_>) -> bool {
    a.rows > 0
        && a.cols > 0
        && b.cols > 0
        && !is_thin(&a, &b, c)
        && c.cs == 1
        && b.cols <= DIRECT_MAX_COLS
        && super::direct::available()
        && direct_gemm(a, b, ends, c)
}

/// A layer's `C ← A·B + 1·biasᵀ`, then ReLU (`x > 0 ? x : +0`) if `relu`: the bits of C
/// filled with bias rows, `gemm(1, A, B, 1, C)` and ReLU, in one pass over C where the
/// direct kernel runs.
pub fn affine(a: MatRef<'_>, b: MatRef<'_>, bias: &[f32], relu: bool, mut c: MatMut<'_>) {
    assert_eq!(a.cols, b.rows, "affine: inner dimensions differ");
    assert_eq!(
        (c.rows, c.cols),
        (a.rows, b.cols),
        "affine: output shape differs"
    );
    assert_eq!(bias.len(), c.cols, "affine: one bias per output column");
    let ends = super::direct::Ends {
        start: super::direct::Start::Bias(bias),
        relu,
    };
    if direct(a, b, ends, &mut c) {
        return;
    }
    for r in 0..c.rows {
        for (j, v) in bias.iter().enumerate() {
            c.data[r * c.rs + j * c.cs] = *v;
        }
    }
    gemm(1.0, a, b, 1.0, c.reborrow());
    if relu {
        for r in 0..c.rows {
            for j in 0..c.cols {
                let v = &mut c.data[r * c.rs + j * c.cs];
                *v = dcil_core::nn::activation::relu(*v);
            }
        }
    }
}

/// Up to this many output columns the direct kernel beats matrixmultiply's packing (twice as
/// fast at the [64, 64] networks' shapes); wider, matrixmultiply's cache blocking wins
/// (`cargo run --release -p dcil-train --example gemm_shapes`).
const DIRECT_MAX_COLS: usize = 128;

thread_local! {
    /// B copied to contiguous rows for the direct kernel (a weight matrix's transpose).
    static B_ROWS: std::cell::Cell<Vec<f32>> = const { std::cell::Cell::new(Vec::new()) };
}

/// `C ← A·B` started and ended as `ends` says (row-major C) by the packing-free kernel, whose
/// bits are matrixmultiply's; B is first copied to contiguous rows if its rows are strided.
/// Returns `false` when the machine lacks the kernel's instructions.
fn direct_gemm(
    a: MatRef<'_>,
    b: MatRef<'_>,
    ends: super::direct::Ends<'_>,
    c: &mut MatMut<'_>,
) -> bool {
    let k = a.cols;
    let ain = super::direct::In {
        data: a.data,
        rs: a.rs,
        cs: a.cs,
    };
    let out = super::direct::Out {
        data: &mut *c.data,
        rows: c.rows,
        cols: c.cols,
        rs: c.rs,
    };
    if b.cs == 1 {
        let bin = super::direct::In {
            data: b.data,
            rs: b.rs,
            cs: 1,
        };
        return split_rows(ain, bin, k, ends, out);
    }
    // Taken out of the thread's slot while in use: a thread that waits in a join may run
    // another product meanwhile (which then fills a buffer of its own).
    let mut rows = B_ROWS.take();
    rows.resize(b.rows * b.cols, 0.0);
    for (p, row) in rows.chunks_exact_mut(b.cols).enumerate() {
        let from = &b.data[p * b.rs..];
        for (j, o) in row.iter_mut().enumerate() {
            *o = from[j * b.cs];
        }
    }
    let bin = super::direct::In {
        data: &rows,
        rs: b.cols,
        cs: 1,
    };
    let done = split_rows(ain, bin, k, ends, out);
    B_ROWS.set(rows);
    done
}

/// Products of at least this many multiply-adds are split in two by rows of C when the
/// thread is in a pool with another thread (a row's entries are computed alike either way,
/// so the bits are the same): the actor's products, which run while no critic does, then
/// take both cores.
const SPLIT_MACS: usize = 1 << 17;

/// The direct kernel on C's rows, in two halves side by side when that pays (above).
fn split_rows(
    a: super::direct::In<'_>,
    b: super::direct::In<'_>,
    k: usize,
    ends: super::direct::Ends<'_>,
    c: super::direct::Out<'_>,
) -> bool {
    let big = c.rows >= 16 && c.rows * c.cols * k >= SPLIT_MACS;
    if !big || rayon::current_thread_index().is_none() || rayon::current_num_threads() < 2 {
        return super::direct::gemm(a, b, k, ends, c);
    }
    let half = c.rows / 2;
    let (top, bottom) = c.data.split_at_mut(half * c.rs);
    let upper = super::direct::Out {
        data: top,
        rows: half,
        cols: c.cols,
        rs: c.rs,
    };
    let lower = super::direct::Out {
        data: bottom,
        rows: c.rows - half,
        cols: c.cols,
        rs: c.rs,
    };
    let a_lower = super::direct::In {
        data: &a.data[half * a.rs..],
        ..a
    };
    let (x, y) = rayon::join(
        || super::direct::gemm(a, b, k, ends, upper),
        || super::direct::gemm(a_lower, b, k, ends, lower),
    );
    x && y
}

#[doc(hidden)]
/// matrixmultiply's blocked kernel, for any shape.
pub fn blocked_gemm(alpha: f32, a: MatRef<'_>, b: MatRef<'_>, beta: f32, c: MatMut<'_>) {
    let (m, k, n) = (a.rows, a.cols, b.cols);
    // The views' spans were checked against their buffers on construction.
    debug_assert!(span(a.rows, a.cols, a.rs, a.cs) <= a.data.len());
    debug_assert!(span(b.rows, b.cols, b.rs, b.cs) <= b.data.len());
    debug_assert!(span(c.rows, c.cols, c.rs, c.cs) <= c.data.len());
    // SAFETY: every element sgemm reads or writes lies inside the corresponding slice (checked
    // spans, non-negative strides); C is borrowed mutably and its row-major strides do not
    // alias; A and B are shared borrows that cannot overlap C.
    unsafe {
        matrixmultiply::sgemm(
            m,
            k,
            n,
            alpha,
            a.data.as_ptr(),
            a.rs as isize,
            a.cs as isize,
            b.data.as_ptr(),
            b.rs as isize,
            b.cs as isize,
            beta,
            c.data.as_mut_ptr(),
            c.rs as isize,
            c.cs as isize,
        );
    }
}

/// Up to this many output columns (or rows), a direct loop beats packing for the blocked
/// kernel: the one- or two-unit output layers of the networks here (measured with
/// `cargo run --release -p dcil-train --example gemm_shapes`).
const THIN: usize = 2;

/// For `rows ≤ like`: the least height of at least `rows` whose products take the same
/// kernels as products of `like` rows, and so give each row the same bits: a row's entries do not depend on the other
/// rows within one kernel, but the thin kernel (at most `THIN` = 2 rows) rounds differently
/// from the blocked ones. A caller pads its call to this height with copies of a row.
pub fn height_like(rows: usize, like: usize) -> usize {
    if like > THIN && rows <= THIN {
        THIN + 1
    } else {
        rows
    }
}

/// Eight independent partial sums, combined pairwise: a fixed order (so deterministic) that
/// the compiler turns into one vector register.
fn dot(a: &[f32], b: &[f32]) -> f32 {
    let mut acc = [0.0f32; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for j in 0..8 {
            acc[j] += x[j] * y[j];
        }
    }
    for (j, (x, y)) in ra.iter().zip(rb).enumerate() {
        acc[j] += x * y;
    }
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7]))
}

/// Whether [`small_gemm`] handles this shape: a thin output with contiguous operand rows.
fn is_thin(a: &MatRef<'_>, b: &MatRef<'_>, c: &MatMut<'_>) -> bool {
    c.cs == 1 && ((b.cols <= THIN && a.cs == 1) || (a.rows <= THIN && b.cs == 1))
}

#[doc(hidden)]
/// `C ← α·A·B + β·C` for the shapes of [`is_thin`]: dot products when C has few columns,
/// scaled-row sums when it has few rows.
pub fn small_gemm(alpha: f32, a: MatRef<'_>, b: MatRef<'_>, beta: f32, c: MatMut<'_>) {
    let (m, k, n) = (a.rows, a.cols, b.cols);
    if n <= THIN && a.cs == 1 {
        let mut bcol = vec![0.0f32; k];
        for j in 0..n {
            for (p, v) in bcol.iter_mut().enumerate() {
                *v = b.data[p * b.rs + j * b.cs];
            }
            for r in 0..m {
                let d = dot(&a.data[r * a.rs..r * a.rs + k], &bcol);
                let v = &mut c.data[r * c.rs + j];
                *v = if beta == 0.0 {
                    alpha * d
                } else {
                    alpha * d + beta * *v
                };
            }
        }
    } else {
        for r in 0..m {
            let row = &mut c.data[r * c.rs..r * c.rs + n];
            if beta == 0.0 {
                row.fill(0.0);
            } else if beta != 1.0 {
                row.iter_mut().for_each(|v| *v *= beta);
            }
            for p in 0..k {
                let s = alpha * a.data[r * a.rs + p * a.cs];
                let brow = &b.data[p * b.rs..p * b.rs + n];
                for (o, x) in row.iter_mut().zip(brow) {
                    *o += s * x;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(a: &[f32], b: &[f32], m: usize, k: usize, n: usize) -> Vec<f32> {
        let mut c = vec![0.0; m * n];
        for i in 0..m {
            for j in 0..n {
                c[i * n + j] = (0..k).map(|p| a[i * k + p] * b[p * n + j]).sum();
            }
        }
        c
    }

    #[test]
    fn matches_naive_products_including_transposes() {
        let (m, k, n) = (5, 7, 3);
        let a: Vec<f32> = (0..m * k).map(|i| (i as f32 * 0.37).sin()).collect();
        let b: Vec<f32> = (0..k * n).map(|i| (i as f32 * 0.11).cos()).collect();
        let want = naive(&a, &b, m, k, n);
        let mut c = vec![f32::NAN; m * n];
        gemm(
            1.0,
            MatRef::row_major(&a, m, k),
            MatRef::row_major(&b, k, n),
            0.0,
            MatMut::row_major(&mut c, m, n),
        );
        for (x, y) in c.iter().zip(&want) {
            assert!((x - y).abs() < 1e-5);
        }
        // (Bᵀ Aᵀ)ᵀ = A B: compute Cᵀ = Bᵀ·Aᵀ into an n × m buffer.
        let mut ct = vec![0.0; n * m];
        gemm(
            1.0,
            MatRef::row_major(&b, k, n).t(),
            MatRef::row_major(&a, m, k).t(),
            0.0,
            MatMut::row_major(&mut ct, n, m),
        );
        for i in 0..m {
            for j in 0..n {
                assert!((ct[j * m + i] - want[i * n + j]).abs() < 1e-5);
            }
        }
        // β accumulates.
        gemm(
            1.0,
            MatRef::row_major(&a, m, k),
            MatRef::row_major(&b, k, n),
            1.0,
            MatMut::row_major(&mut c, m, n),
        );
        for (x, y) in c.iter().zip(&want) {
            assert!((x - 2.0 * y).abs() < 1e-5);
        }
    }

    #[test]
    fn thin_shapes_take_the_small_path_and_agree() {
        for (m, k, n) in [
            (256, 6, 64),
            (256, 64, 1),
            (1, 256, 64),
            (64, 256, 2),
            (2, 2, 2),
            (9, 9, 9),
        ] {
            let a: Vec<f32> = (0..m * k).map(|i| (i as f32 * 0.37).sin()).collect();
            let b: Vec<f32> = (0..k * n).map(|i| (i as f32 * 0.11).cos()).collect();
            let want = naive(&a, &b, m, k, n);
            for beta in [0.0, 1.0, 0.5] {
                let mut c: Vec<f32> = (0..m * n).map(|i| i as f32 * 0.01).collect();
                let old = c.clone();
                gemm(
                    2.0,
                    MatRef::row_major(&a, m, k),
                    MatRef::row_major(&b, k, n),
                    beta,
                    MatMut::row_major(&mut c, m, n),
                );
                for ((x, y), o) in c.iter().zip(&want).zip(&old) {
                    assert!(
                        (x - (2.0 * y + beta * o)).abs() < 1e-3,
                        "{m}x{k}x{n} β={beta}"
                    );
                }
            }
            // Transposed operands.
            let mut c = vec![0.0; n * m];
            gemm(
                1.0,
                MatRef::row_major(&b, k, n).t(),
                MatRef::row_major(&a, m, k).t(),
                0.0,
                MatMut::row_major(&mut c, n, m),
            );
            for i in 0..m {
                for j in 0..n {
                    assert!((c[j * m + i] - want[i * n + j]).abs() < 1e-3);
                }
            }
        }
    }

    /// The direct kernel's contract: matrixmultiply's bits, for every layout the networks use
    /// (plain, transposed A, strided B rows) and depths past one block of k (shapes that are
    /// not thin: those take `small_gemm`).
    #[test]
    fn the_direct_kernel_gives_matrixmultiplys_bits() {
        direct_bits();
    }

    /// A row of a layer's product has the same bits in a call of `like` rows as in a call of
    /// its first rows padded to `height_like(rows, like)` with copies of the last: the
    /// contract the chaining bonus's once-per-skill values rest on.
    #[test]
    fn padded_heights_give_a_rows_bits() {
        let (k, n) = (64, 64);
        let b: Vec<f32> = (0..k * n).map(|i| (i as f32 * 0.11).cos()).collect();
        let bias: Vec<f32> = (0..n).map(|i| (i as f32 * 0.3).sin()).collect();
        for like in 1..=7 {
            let a: Vec<f32> = (0..like * k).map(|i| (i as f32 * 0.37).sin()).collect();
            let mut want = vec![0.0; like * n];
            affine(
                MatRef::row_major(&a, like, k),
                MatRef::row_major(&b, k, n),
                &bias,
                true,
                MatMut::row_major(&mut want, like, n),
            );
            for rows in 1..=like {
                let h = height_like(rows, like);
                assert!((rows..=like.max(rows)).contains(&h), "{rows} {like} {h}");
                let mut pa = a[..rows * k].to_vec();
                for _ in rows..h {
                    pa.extend_from_within((rows - 1) * k..rows * k);
                }
                let mut got = vec![0.0; h * n];
                affine(
                    MatRef::row_major(&pa, h, k),
                    MatRef::row_major(&b, k, n),
                    &bias,
                    true,
                    MatMut::row_major(&mut got, h, n),
                );
                let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(
                    bits(&got[..rows * n]),
                    bits(&want[..rows * n]),
                    "{rows} of {like}"
                );
            }
        }
    }

    /// The same inside a pool of two threads, where the large products are split by rows.
    #[test]
    fn split_products_give_the_same_bits() {
        std::thread::spawn(|| {
            assert_eq!(crate::sac::adopt_thread(2).unwrap(), 2);
            direct_bits();
        })
        .join()
        .unwrap();
    }

    fn direct_bits() {
        let shapes = [
            (256, 6, 64),
            (256, 64, 64),
            (64, 256, 64),
            (64, 256, 7),
            (7, 300, 70),
            (5, 513, 33),
            (3, 9, 17),
        ];
        for (m, k, n) in shapes {
            let a: Vec<f32> = (0..m * k).map(|i| (i as f32 * 0.37).sin()).collect();
            let b: Vec<f32> = (0..k * n).map(|i| (i as f32 * 0.11).cos() * 3.0).collect();
            let start: Vec<f32> = (0..m * n).map(|i| (i as f32 * 0.7).sin()).collect();
            // A as m × k row-major and as the transpose of a k × m buffer; B as k × n
            // row-major and as the transpose of an n × k buffer.
            let at: Vec<f32> = (0..k * m).map(|i| a[(i % m) * k + i / m]).collect();
            let bt: Vec<f32> = (0..n * k).map(|i| b[(i % k) * n + i / k]).collect();
            let a_views = [
                MatRef::row_major(&a, m, k),
                MatRef::row_major(&at, k, m).t(),
            ];
            let b_views = [
                MatRef::row_major(&b, k, n),
                MatRef::row_major(&bt, n, k).t(),
            ];
            for av in a_views {
                for bv in b_views {
                    for beta in [0.0, 1.0] {
                        let mut got = start.clone();
                        let mut want = start.clone();
                        gemm(1.0, av, bv, beta, MatMut::row_major(&mut got, m, n));
                        blocked_gemm(1.0, av, bv, beta, MatMut::row_major(&mut want, m, n));
                        let same = got
                            .iter()
                            .zip(&want)
                            .all(|(x, y)| x.to_bits() == y.to_bits());
                        assert!(same, "{m}x{k}x{n} β={beta}");
                    }
                }
            }
        }
    }

    #[test]
    #[should_panic(expected = "inner dimensions")]
    fn shape_errors_are_caught() {
        let a = [0.0; 6];
        let mut c = [0.0; 4];
        gemm(
            1.0,
            MatRef::row_major(&a, 2, 3),
            MatRef::row_major(&a, 2, 3),
            0.0,
            MatMut::row_major(&mut c, 2, 2),
        );
    }
}
