//! Slice kernels with the arithmetic order of the [crate::nn] contract.
//!
//! The fixed-size layers call these with arrays (so the compiler knows every length), and the
//! trainer calls them with run-time sizes for its single-sample actions; both therefore compute
//! identical bits. Mismatched lengths never panic: the kernels work on the common prefix.

/// `out[o] = b[o] + Σ_i w[o·n + i]·x[i]` with `n = x.len()`, row-major `w`, summed left to right.
///
/// Rows beyond `min(out.len(), b.len(), w.len() / n)` are not written.
///
/// Eight rows are computed together so that each `x[i]` is loaded once for eight
/// multiply-adds (register blocking, about 3.4 instructions per multiply-accumulate on a
/// Cortex-M4F instead of about 8.7 for one row at a time). Every row still accumulates in the
/// same order, so the result is bit for bit that of [`dot_from`] row by row.
#[inline]
pub fn affine_into(w: &[f32], b: &[f32], x: &[f32], out: &mut [f32]) {
    let n = x.len();
    if n == 0 {
        for (o, b) in out.iter_mut().zip(b) {
            *o = *b;
        }
        return;
    }
    let rows = out.len().min(b.len()).min(w.len() / n);
    let out = out.get_mut(..rows).unwrap_or_default();
    let w = w.get(..rows * n).unwrap_or_default();
    let block_len = match n.checked_mul(BLOCK) {
        Some(len) if len > 0 => len,
        _ => {
            for ((o, bias), row) in out.iter_mut().zip(b).zip(w.chunks_exact(n)) {
                *o = dot_from(*bias, row, x);
            }
            return;
        }
    };
    let mut out_blocks = out.chunks_exact_mut(BLOCK);
    let mut w_blocks = w.chunks_exact(block_len);
    let mut b_blocks = b.chunks_exact(BLOCK);
    for ((o, wb), bb) in (&mut out_blocks).zip(&mut w_blocks).zip(&mut b_blocks) {
        block8(o, wb, bb, x);
    }
    let tail_rows = out_blocks.into_remainder();
    let tail_w = w_blocks.remainder();
    for ((o, bias), row) in tail_rows
        .iter_mut()
        .zip(b_blocks.remainder())
        .zip(tail_w.chunks_exact(n))
    {
        *o = dot_from(*bias, row, x);
    }
}

const BLOCK: usize = 8;

/// [`affine_into`] for sizes known at compile time: the same arithmetic (so the same bits),
/// but with the row stride a constant the compiler folds into load offsets instead of
/// pointer arithmetic.
/// With `RELU`, the activation is applied as each output is stored (the same bits as a
/// separate pass, one pass less).
#[inline]
#[allow(
    clippy::indexing_slicing,
    reason = "i < I indexes [f32; I] arrays; the firmware's link-time check proves no panic path"
)]
pub fn affine_fixed<const I: usize, const O: usize, const RELU: bool>(
    w: &[[f32; I]; O],
    b: &[f32; O],
    x: &[f32; I],
    out: &mut [f32; O],
) {
    let act = |v: f32| if RELU { super::activation::relu(v) } else { v };
    let mut rows = w.chunks_exact(BLOCK);
    let mut outs = out.chunks_exact_mut(BLOCK);
    let mut biases = b.chunks_exact(BLOCK);
    for ((rb, ob), bb) in (&mut rows).zip(&mut outs).zip(&mut biases) {
        let ([r0, r1, r2, r3, r4, r5, r6, r7], &[b0, b1, b2, b3, b4, b5, b6, b7]) = (rb, bb) else {
            continue;
        };
        // Eight scalars rather than an array, so the accumulators stay in registers.
        let (mut a0, mut a1, mut a2, mut a3) = (b0, b1, b2, b3);
        let (mut a4, mut a5, mut a6, mut a7) = (b4, b5, b6, b7);
        for i in 0..I {
            let xi = x[i];
            a0 += r0[i] * xi;
            a1 += r1[i] * xi;
            a2 += r2[i] * xi;
            a3 += r3[i] * xi;
            a4 += r4[i] * xi;
            a5 += r5[i] * xi;
            a6 += r6[i] * xi;
            a7 += r7[i] * xi;
        }
        for (o, a) in ob.iter_mut().zip([a0, a1, a2, a3, a4, a5, a6, a7]) {
            *o = act(a);
        }
    }
    for ((o, bias), row) in outs
        .into_remainder()
        .iter_mut()
        .zip(biases.remainder())
        .zip(rows.remainder())
    {
        *o = act(dot_from(*bias, row, x));
    }
}

#[inline(always)]
fn block8(out: &mut [f32], w: &[f32], b: &[f32], x: &[f32]) {
    let n = x.len();
    let mut acc = [0.0f32; BLOCK];
    for (a, bias) in acc.iter_mut().zip(b) {
        *a = *bias;
    }
    let mut r = w.chunks_exact(n);
    let (Some(r0), Some(r1), Some(r2), Some(r3), Some(r4), Some(r5), Some(r6), Some(r7)) = (
        r.next(),
        r.next(),
        r.next(),
        r.next(),
        r.next(),
        r.next(),
        r.next(),
        r.next(),
    ) else {
        // Not reached (callers pass eight rows); the row-by-row sum gives the same bits.
        for ((o, bias), row) in out.iter_mut().zip(b).zip(w.chunks_exact(n)) {
            *o = dot_from(*bias, row, x);
        }
        return;
    };
    let [a0, a1, a2, a3, a4, a5, a6, a7] = &mut acc;
    for ((((((((xi, w0), w1), w2), w3), w4), w5), w6), w7) in x
        .iter()
        .zip(r0)
        .zip(r1)
        .zip(r2)
        .zip(r3)
        .zip(r4)
        .zip(r5)
        .zip(r6)
        .zip(r7)
    {
        *a0 += w0 * xi;
        *a1 += w1 * xi;
        *a2 += w2 * xi;
        *a3 += w3 * xi;
        *a4 += w4 * xi;
        *a5 += w5 * xi;
        *a6 += w6 * xi;
        *a7 += w7 * xi;
    }
    for (o, a) in out.iter_mut().zip(&acc) {
        *o = *a;
    }
}

/// `init + Σ row[i]·x[i]`, left to right, separate multiply and add.
#[inline(always)]
pub fn dot_from(init: f32, row: &[f32], x: &[f32]) -> f32 {
    let mut acc = init;
    for (w, x) in row.iter().zip(x) {
        acc += w * x;
    }
    acc
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn affine_matches_hand_computation() {
        let w = [1.0, 2.0, 3.0, -1.0, 0.5, 0.25];
        let b = [0.5, -0.5];
        let x = [1.0, 2.0, 4.0];
        let mut out = [0.0; 2];
        affine_into(&w, &b, &x, &mut out);
        assert_eq!(out, [0.5 + 1.0 + 4.0 + 12.0, -0.5 - 1.0 + 1.0 + 1.0]);
    }

    #[test]
    fn affine_with_short_slices_does_not_panic() {
        let mut out = [7.0; 3];
        affine_into(&[1.0, 1.0], &[0.0, 0.0, 0.0], &[1.0, 1.0], &mut out);
        assert_eq!(out, [2.0, 7.0, 7.0]);
        affine_into(&[], &[1.0, 2.0], &[], &mut out);
        assert_eq!(out, [1.0, 2.0, 7.0]);
    }

    #[test]
    fn blocked_rows_equal_row_by_row_bits() {
        // 19 rows (two blocks of eight and a tail of three) of 13 inputs.
        let (rows, n) = (19, 13);
        let w: [f32; 19 * 13] = core::array::from_fn(|k| libm::sinf(k as f32 * 0.731) * 3.0);
        let b: [f32; 19] = core::array::from_fn(|k| libm::cosf(k as f32) * 0.1);
        let x: [f32; 13] = core::array::from_fn(|k| libm::sinf(k as f32 * 1.37 + 0.2) * 7.0);
        let mut out = [0.0f32; 19];
        affine_into(&w, &b, &x, &mut out);
        for r in 0..rows {
            let want = dot_from(b[r], &w[r * n..(r + 1) * n], &x);
            assert_eq!(out[r].to_bits(), want.to_bits(), "row {r}");
        }
    }

    #[test]
    fn fixed_size_kernel_equals_the_slice_kernel_bit_for_bit() {
        let w: [[f32; 13]; 19] = core::array::from_fn(|r| {
            core::array::from_fn(|k| libm::sinf((r * 13 + k) as f32 * 0.731) * 3.0)
        });
        let b: [f32; 19] = core::array::from_fn(|k| libm::cosf(k as f32) * 0.1);
        let x: [f32; 13] = core::array::from_fn(|k| libm::sinf(k as f32 * 1.37 + 0.2) * 7.0);
        let (mut a, mut c) = ([0.0f32; 19], [0.0f32; 19]);
        affine_into(w.as_flattened(), &b, &x, &mut a);
        affine_fixed::<13, 19, false>(&w, &b, &x, &mut c);
        assert_eq!(a.map(f32::to_bits), c.map(f32::to_bits));
    }

    #[test]
    fn summation_order_is_left_to_right() {
        // 1e8 + 1 - 1e8 is 0 in f32 when summed left to right from the bias.
        let out = dot_from(1.0e8, &[1.0, -1.0e8], &[1.0, 1.0]);
        assert_eq!(out.to_bits(), 0.0f32.to_bits());
    }
}
