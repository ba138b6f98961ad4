//! Int8 inference: weights quantised per output channel, each layer's input per tensor.
//!
//! ## Arithmetic contract
//! A layer with input multiplier `m`, per-row weights `q[o][i]` (i8), output scales `s[o]` and
//! biases `b[o]` (f32) computes
//!
//! ```text
//! v      = clamp(x[i] · m, lo, hi)                 (NaN → 0)
//! x_q[i] = trunc(v + 0.5) if v ≥ 0, trunc(v − 0.5) otherwise   (f32, then an integer)
//! acc[o] = Σ_i q[o][i] · x_q[i]                    (i32)
//! y[o]   = (acc[o] as f32) · s[o] + b[o]           (one rounding each, never fused)
//! ```
//!
//! The first layer's input (the normalised `[state, goal]`, where the resolution matters and
//! the layer is small) is quantised to i16, `[lo, hi] = [−32767, 32767]`; the hidden layers'
//! inputs are ReLU outputs, never negative, quantised to u8, `[0, 255]`. The integer sums are
//! exact in any order: |q·x| ≤ 128·32767 over at most 264 inputs, and ≤ 128·255 over at most
//! 65,535, both below 2³¹. That is what lets the Cortex-M4's packed 16-bit multiply-accumulates
//! (SMLAD) sum two products per instruction and still give the host's bits. The f32 steps are
//! IEEE operations on the same values everywhere.
//!
//! Weights and hidden activations are held as bytes (`u8`; a weight is its two's-complement
//! byte), so weights are read in place from a blob without any cast of the blob's bytes.

use super::activation;

/// The largest magnitude of a quantised weight.
pub const W_MAX: f32 = 127.0;
/// The largest magnitude of the quantised first-layer input (i16).
pub const IN_MAX: f32 = 32767.0;
/// The largest quantised hidden activation (u8).
pub const HIDDEN_MAX: f32 = 255.0;

/// `v` clamped to `[lo, hi]` (NaN giving 0) and rounded half away from zero as
/// `trunc(v ± 0.5)` in f32: one add and a truncating conversion, a few instructions where
/// `roundf` takes tens. (For the float just below 0.5 the add rounds up to 1.0, so this is not
/// `roundf` in the last ulp; it is the contract, the same bits everywhere.) `lo` and `hi` are
/// integers within ±2²⁴, so the result is exact in i32.
#[inline(always)]
fn round_clamped(v: f32, lo: f32, hi: f32) -> i32 {
    let c = if v.is_nan() {
        0.0
    } else if v > hi {
        hi
    } else if v < lo {
        lo
    } else {
        v
    };
    (if c >= 0.0 { c + 0.5 } else { c - 0.5 }) as i32
}

/// A weight `w / scale` as its two's-complement byte: `clamp(round(·), −127, 127)`.
#[inline]
pub fn quantize_weight(w: f32, scale: f32) -> u8 {
    // Within ±127, so the conversion to a byte is exact.
    round_clamped(w / scale, -W_MAX, W_MAX) as u8
}

/// The first layer's input: `clamp(round(x · mul), −32767, 32767)`.
#[inline(always)]
pub fn quantize_input(x: f32, mul: f32) -> i16 {
    round_clamped(x * mul, -IN_MAX, IN_MAX) as i16
}

/// A hidden activation: `clamp(round(x · mul), 0, 255)`.
#[inline(always)]
pub fn quantize_hidden(x: f32, mul: f32) -> u8 {
    round_clamped(x * mul, 0.0, HIDDEN_MAX) as u8
}

/// Where the first layer's input `i` (of `n`) is kept once quantised: in whole groups of four
/// as `(x0, x2, x1, x3)`, the order in which SXTB16 unpacks a word of four weights, so that the
/// DSP path multiplies word by word; a last partial group in order. The permutation is its own
/// inverse.
#[inline(always)]
pub const fn input_slot(i: usize, n: usize) -> usize {
    if i < n - n % 4 {
        match i % 4 {
            1 => i + 1,
            2 => i - 1,
            _ => i,
        }
    } else {
        i
    }
}

/// Quantises the first layer's input `x` into `q` (the common prefix), each value at its
/// [`input_slot`].
#[inline]
pub fn quantize_input_into(x: &[f32], mul: f32, q: &mut [i16]) {
    let n = x.len().min(q.len());
    for (i, v) in x.iter().take(n).enumerate() {
        if let Some(d) = q.get_mut(input_slot(i, n)) {
            *d = quantize_input(*v, mul);
        }
    }
}

/// `Σ w[i]·x[i]` over the common prefix `n`, `w` read as i8, `q` the input as
/// [`quantize_input_into`] keeps it (the first layer).
#[inline]
pub fn dot_input(w: &[u8], q: &[i16]) -> i32 {
    #[cfg(dcil_dsp)]
    {
        dsp::dot_input_pair(w, w, q).0
    }
    #[cfg(not(dcil_dsp))]
    {
        dot_input_scalar(w, q)
    }
}

/// [`dot_input`] of two rows with the same input.
#[inline]
pub fn dot_input_pair(w0: &[u8], w1: &[u8], q: &[i16]) -> (i32, i32) {
    #[cfg(dcil_dsp)]
    {
        dsp::dot_input_pair(w0, w1, q)
    }
    #[cfg(not(dcil_dsp))]
    {
        (dot_input_scalar(w0, q), dot_input_scalar(w1, q))
    }
}

/// [`dot_input`] a group of four at a time (what the DSP path must equal).
#[inline]
pub fn dot_input_scalar(w: &[u8], q: &[i16]) -> i32 {
    let n = w.len().min(q.len());
    let (wc, wt) = w.get(..n).unwrap_or_default().as_chunks::<4>();
    let (qc, qt) = q.get(..n).unwrap_or_default().as_chunks::<4>();
    let mut acc = 0i32;
    for ([w0, w1, w2, w3], [x0, x2, x1, x3]) in wc.iter().zip(qc) {
        let p = |w: &u8, x: &i16| i32::from(*w as i8) * i32::from(*x);
        acc = acc
            .wrapping_add(p(w0, x0))
            .wrapping_add(p(w1, x1))
            .wrapping_add(p(w2, x2))
            .wrapping_add(p(w3, x3));
    }
    acc.wrapping_add(dot_scalar(wt, qt))
}

/// `Σ w[i]·x[i]` one product at a time, `w` read as i8 (wrapping, which the contract's bounds
/// never reach).
#[inline(always)]
fn dot_scalar<T: Copy + Into<i32>>(w: &[u8], x: &[T]) -> i32 {
    let mut acc = 0i32;
    for (w, x) in w.iter().zip(x) {
        acc = acc.wrapping_add(i32::from(*w as i8) * (*x).into());
    }
    acc
}

/// `Σ w[i]·x[i]` over the common prefix, `w` read as i8 and `x` as u8 (the hidden layers).
#[inline]
pub fn dot_hidden(w: &[u8], x: &[u8]) -> i32 {
    #[cfg(dcil_dsp)]
    {
        dsp::dot(w, x)
    }
    #[cfg(not(dcil_dsp))]
    {
        dot_hidden_scalar(w, x)
    }
}

/// [`dot_hidden`] of two rows with the same input.
#[inline]
pub fn dot_hidden_pair(w0: &[u8], w1: &[u8], x: &[u8]) -> (i32, i32) {
    #[cfg(dcil_dsp)]
    {
        dsp::dot_pair(w0, w1, x)
    }
    #[cfg(not(dcil_dsp))]
    {
        (dot_hidden_scalar(w0, x), dot_hidden_scalar(w1, x))
    }
}

/// [`dot_hidden`] one product at a time (what the DSP path must equal).
#[inline]
pub fn dot_hidden_scalar(w: &[u8], x: &[u8]) -> i32 {
    dot_scalar(w, x)
}

/// `(acc as f32) · scale + bias`, the layer's output before its activation.
#[inline(always)]
pub fn dequantize(acc: i32, scale: f32, bias: f32) -> f32 {
    acc as f32 * scale + bias
}

/// The Cortex-M4/M7 path: SXTB16 and UXTB16 split a word of four bytes into two pairs of
/// 16-bit halves (bytes 0 and 2, or 1 and 3 after a rotation), SMLAD multiplies both pairs and
/// adds them to the accumulator: four products in six instructions and two loads.
#[cfg(dcil_dsp)]
#[allow(
    unsafe_code,
    reason = "inline assembly of the DSP extension; no memory access"
)]
mod dsp;

/// A dense int8 layer with `I` inputs and `O` outputs, borrowing its values (from a blob's
/// bytes, in place).
#[derive(Debug, Clone, Copy)]
pub struct QDense<'w, const I: usize, const O: usize> {
    in_mul: f32,
    w: &'w [[u8; I]; O],
    scale: &'w [[u8; 4]; O],
    bias: &'w [[u8; 4]; O],
}

impl<'w, const I: usize, const O: usize> QDense<'w, I, O> {
    /// A layer over its input multiplier, row-major i8 weights `w[o][i]` and little-endian f32
    /// output scales and biases.
    pub const fn new(
        in_mul: f32,
        w: &'w [[u8; I]; O],
        scale: &'w [[u8; 4]; O],
        bias: &'w [[u8; 4]; O],
    ) -> Self {
        Self {
            in_mul,
            w,
            scale,
            bias,
        }
    }

    /// The input multiplier `m`.
    pub fn in_mul(&self) -> f32 {
        self.in_mul
    }

    /// The quantised weights, row-major, as two's-complement bytes.
    pub fn weights(&self) -> &'w [[u8; I]; O] {
        self.w
    }

    /// As the first layer: quantises `x` to i16 into `xq`, writes `relu(y)` into `out`.
    #[inline]
    pub fn forward_input(&self, x: &[f32; I], xq: &mut [i16; I], out: &mut [f32; O]) {
        quantize_input_into(x, self.in_mul, xq);
        self.outputs_paired::<true>(|a, b| dot_input_pair(a, b, xq), |r| dot_input(r, xq), out);
    }

    /// As a hidden or output layer: quantises `x` (ReLU outputs) to u8 into `xq`, writes `y`
    /// (through ReLU with `RELU`) into `out`.
    #[inline]
    pub fn forward_hidden<const RELU: bool>(
        &self,
        x: &[f32; I],
        xq: &mut [u8; I],
        out: &mut [f32; O],
    ) {
        for (q, x) in xq.iter_mut().zip(x) {
            *q = quantize_hidden(*x, self.in_mul);
        }
        self.outputs_paired::<RELU>(|a, b| dot_hidden_pair(a, b, xq), |r| dot_hidden(r, xq), out);
    }

    /// One output from its integer sum.
    #[inline(always)]
    fn output<const RELU: bool>(&self, acc: i32, s: &[u8; 4], b: &[u8; 4]) -> f32 {
        let y = dequantize(acc, f32::from_le_bytes(*s), f32::from_le_bytes(*b));
        if RELU { activation::relu(y) } else { y }
    }

    /// The outputs, two rows at a time (`pair`: each input word is loaded and unpacked once for
    /// both), an odd last row with `one`.
    #[inline(always)]
    fn outputs_paired<const RELU: bool>(
        &self,
        pair: impl Fn(&[u8; I], &[u8; I]) -> (i32, i32),
        one: impl Fn(&[u8; I]) -> i32,
        out: &mut [f32; O],
    ) {
        let mut rows = self.w.chunks_exact(2);
        let mut outs = out.chunks_exact_mut(2);
        let mut scales = self.scale.chunks_exact(2);
        let mut biases = self.bias.chunks_exact(2);
        for (((r, o), s), b) in (&mut rows).zip(&mut outs).zip(&mut scales).zip(&mut biases) {
            let ([r0, r1], [o0, o1], [s0, s1], [b0, b1]) = (r, o, s, b) else {
                continue;
            };
            let (a0, a1) = pair(r0, r1);
            *o0 = self.output::<RELU>(a0, s0, b0);
            *o1 = self.output::<RELU>(a1, s1, b1);
        }
        for (((r, o), s), b) in rows
            .remainder()
            .iter()
            .zip(outs.into_remainder())
            .zip(scales.remainder())
            .zip(biases.remainder())
        {
            *o = self.output::<RELU>(one(r), s, b);
        }
    }
}

/// The quantised activations of a [`QMlp`] forward pass (caller-owned).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QScratch<const I: usize, const H1: usize, const H2: usize> {
    /// The quantised input (i16), each value at its [`input_slot`].
    pub input: [i16; I],
    /// The quantised first hidden layer.
    pub h1: [u8; H1],
    /// The quantised second hidden layer.
    pub h2: [u8; H2],
}

impl<const I: usize, const H1: usize, const H2: usize> QScratch<I, H1, H2> {
    /// Zeroed scratch.
    pub const ZERO: Self = Self {
        input: [0; I],
        h1: [0; H1],
        h2: [0; H2],
    };
}

/// The int8 form of [`Mlp`](super::Mlp): `I → H1 → H2 → O`, ReLU hidden layers, linear output.
#[derive(Debug, Clone, Copy)]
pub struct QMlp<'w, const I: usize, const H1: usize, const H2: usize, const O: usize> {
    /// Input → first hidden layer.
    pub l1: QDense<'w, I, H1>,
    /// First → second hidden layer.
    pub l2: QDense<'w, H1, H2>,
    /// Second hidden layer → output.
    pub l3: QDense<'w, H2, O>,
}

impl<const I: usize, const H1: usize, const H2: usize, const O: usize> QMlp<'_, I, H1, H2, O> {
    /// Runs the network on `x`: hidden activations (f32) in `scratch`, their quantised forms
    /// in `q`, the output in `out`.
    #[inline]
    pub fn forward_into(
        &self,
        x: &[f32; I],
        scratch: &mut super::MlpScratch<H1, H2>,
        q: &mut QScratch<I, H1, H2>,
        out: &mut [f32; O],
    ) {
        self.l1.forward_input(x, &mut q.input, &mut scratch.h1);
        self.l2
            .forward_hidden::<true>(&scratch.h1, &mut q.h1, &mut scratch.h2);
        self.l3.forward_hidden::<false>(&scratch.h2, &mut q.h2, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantizers_round_half_away_and_saturate() {
        let w = |x: f32| quantize_weight(x, 1.0) as i8;
        assert_eq!(
            [w(0.5), w(-0.5), w(1.49), w(126.6), w(300.0), w(-300.0)],
            [1, -1, 1, 127, 127, -127]
        );
        assert_eq!(w(f32::NAN), 0);
        let i = |x: f32| quantize_input(x, 1.0);
        assert_eq!(
            [i(-2.5), i(40000.0), i(-40000.0), i(f32::NAN)],
            [-3, 32767, -32767, 0]
        );
        // trunc(v + 0.5) in f32: the float below 0.5 rounds up (the add rounds to 1.0).
        assert_eq!(i(0.49999997), 1);
        assert_eq!(
            [i(0.4999999), i(-0.4999999), i(2.5), i(-1.5)],
            [0, 0, 3, -2]
        );
        let h = |x: f32| quantize_hidden(x, 1.0);
        assert_eq!(
            [h(-3.0), h(2.5), h(254.6), h(1e9), h(f32::NAN)],
            [0, 3, 255, 255, 0]
        );
    }

    #[test]
    fn dots_read_weights_as_signed() {
        let w = [0xFFu8, 2, 0x80, 127, 3];
        let x = [1u8, 0xFE, 1, 255, 9];
        // −1·1 + 2·254 + (−128)·1 + 127·255 + 3·9
        assert_eq!(dot_hidden_scalar(&w, &x), -1 + 508 - 128 + 32385 + 27);
        assert_eq!(dot_hidden(&w, &x), dot_hidden_scalar(&w, &x));
        let v = [3u8, 0x81, 7, 1, 0xF0];
        assert_eq!(
            dot_hidden_pair(&w, &v, &x),
            (dot_hidden_scalar(&w, &x), dot_hidden_scalar(&v, &x))
        );
        assert_eq!(dot_input(&w[..2], &[-32767, 3]), 32767 + 6);
        // A whole group is kept as (x0, x2, x1, x3).
        let x: [f32; 6] = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let mut q = [0i16; 6];
        quantize_input_into(&x, 1.0, &mut q);
        assert_eq!(q, [1, 3, 2, 4, 5, 6]);
        let w6 = [1u8, 0xFF, 2, 0, 3, 0xFE];
        // 1·1 − 1·2 + 2·3 + 0·4 + 3·5 − 2·6
        assert_eq!(dot_input_scalar(&w6, &q), 1 - 2 + 6 + 15 - 12);
        assert_eq!(dot_input(&w6, &q), dot_input_scalar(&w6, &q));
        assert_eq!(dot_input_pair(&w6, &w, &q).0, dot_input_scalar(&w6, &q));
        assert_eq!(
            (0..9)
                .map(|i| input_slot(i, 9))
                .collect::<heapless::Vec<usize, 9>>(),
            [0, 2, 1, 3, 4, 6, 5, 7, 8]
        );
    }

    #[test]
    fn the_widest_sums_stay_within_i32() {
        // 264 inputs of −128·−32767 and 65,535 of −128·255: no wrap, so any order is exact.
        assert!(264i64 * 128 * 32767 < i64::from(i32::MAX));
        assert!(65_535i64 * 128 * 255 < i64::from(i32::MAX));
    }

    #[test]
    fn layers_match_hand_computation() {
        let w = [[2u8, 0xFF], [0, 1]];
        let s = [0.5f32.to_le_bytes(), 0.25f32.to_le_bytes()];
        let b = [1.0f32.to_le_bytes(), (-8.0f32).to_le_bytes()];
        let l = QDense::<2, 2>::new(10.0, &w, &s, &b);
        let mut out = [0.0f32; 2];
        let mut xi = [0i16; 2];
        l.forward_input(&[0.31, -0.5], &mut xi, &mut out);
        // x_q = (3, −5) (two inputs: no whole group, kept in order); row 0: 2·3 − 1·(−5) = 11
        // → 5.5 + 1; row 1: −5 → −1.25 − 8, ReLU.
        assert_eq!(xi, [3, -5]);
        assert_eq!(out, [6.5, 0.0]);
        let mut xh = [0u8; 2];
        l.forward_hidden::<false>(&[0.31, -0.5], &mut xh, &mut out);
        // x_q = (3, 0): row 0: 6 → 3 + 1; row 1: 0 → −8.
        assert_eq!(xh, [3, 0]);
        assert_eq!(out, [4.0, -8.0]);
    }
}
