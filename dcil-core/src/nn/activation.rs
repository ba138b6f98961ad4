//! Scalar activations: the only place where math functions are called for inference.
//!
//! `libm` is used instead of `f32` methods because std's `tanh` and libm's differ in the last
//! bit on a few percent of inputs; the device has only libm.

/// ReLU with a fixed answer for every input: `x` if `x > 0`, else `+0.0` (NaN and `-0.0` give
/// `+0.0`).
#[inline(always)]
pub fn relu(x: f32) -> f32 {
    if x > 0.0 { x } else { 0.0 }
}

/// Hyperbolic tangent through libm.
#[inline(always)]
pub fn tanh(x: f32) -> f32 {
    libm::tanhf(x)
}

/// Applies [`relu`] to every element.
#[inline]
pub fn relu_in_place(xs: &mut [f32]) {
    for x in xs {
        *x = relu(*x);
    }
}
