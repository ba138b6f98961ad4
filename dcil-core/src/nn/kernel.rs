//! Slice kernels with the arithmetic order of the [crate::nn] contract.
//!
//! The fixed-size layers call these with arrays (so the compiler knows every length), and the
//! trainer calls them with run-time sizes for its single-sample actions; both therefore compute
//! identical bits. Mismatched lengths never panic: the kernels work on the common prefix.

/// `out[o] = b[o] + Σ_i w[o·n + i]·x[i]` with `n = x.len()`, row-major `w`, summed left to right.
///
/// Rows beyond `min(out.len(), b.len(), w.len() / n)` are not written.
#[inline]
pub fn affine_into(w: &[f32], b: &[f32], x: &[f32], out: &mut [f32]) {
    let n = x.len();
    if n == 0 {
        for (o, b) in out.iter_mut().zip(b) {
            *o = *b;
        }
        return;
    }
    for ((o, b), row) in out.iter_mut().zip(b).zip(w.chunks_exact(n)) {
        *o = dot_from(*b, row, x);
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
    fn summation_order_is_left_to_right() {
        // 1e8 + 1 - 1e8 is 0 in f32 when summed left to right from the bias.
        let out = dot_from(1.0e8, &[1.0, -1.0e8], &[1.0, 1.0]);
        assert_eq!(out.to_bits(), 0.0f32.to_bits());
    }
}
