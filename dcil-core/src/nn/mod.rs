//! Fixed-size neural-network inference.
//!
//! Shapes live in the types (`Dense<I, O>`, `Mlp<I, H1, H2, O>`), so a forward pass has no
//! run-time shape checks and no panic path. Weights are borrowed (`&'w [[f32; I]; O]`): they can
//! sit in a `static` in flash, in a caller-owned [`MlpParams`], or be read in place from an
//! aligned policy blob.
//!
//! ## Arithmetic contract
//! Every output is `b[o] + w[o][0]·x[0] + w[o][1]·x[1] + …`, accumulated left to right, one
//! rounding for the multiply and one for the add (never a fused multiply-add), with activations
//! from [`activation`] (libm only). The trainer's single-sample path calls the same
//! [`kernel`] functions, which is what makes trainer, host runtime and microcontroller agree
//! bit for bit. The int8 network ([`quant`]) has its own contract, stated there.

/// The network of a policy: f32 weights, or int8 weights with per-output-channel scales.
#[derive(Debug, Clone, Copy)]
pub enum Actor<'w, const I: usize, const H1: usize, const H2: usize, const O: usize> {
    /// The trained network as it is.
    F32(Mlp<'w, I, H1, H2, O>),
    /// Its post-training int8 quantisation.
    Int8(QMlp<'w, I, H1, H2, O>),
}

impl<'w, const I: usize, const H1: usize, const H2: usize, const O: usize>
    From<Mlp<'w, I, H1, H2, O>> for Actor<'w, I, H1, H2, O>
{
    fn from(m: Mlp<'w, I, H1, H2, O>) -> Self {
        Self::F32(m)
    }
}

impl<'w, const I: usize, const H1: usize, const H2: usize, const O: usize>
    From<QMlp<'w, I, H1, H2, O>> for Actor<'w, I, H1, H2, O>
{
    fn from(m: QMlp<'w, I, H1, H2, O>) -> Self {
        Self::Int8(m)
    }
}

impl<const I: usize, const H1: usize, const H2: usize, const O: usize> Actor<'_, I, H1, H2, O> {
    /// Runs the network on `x` (`q` is used by the int8 network only).
    #[inline]
    pub fn forward_into(
        &self,
        x: &[f32; I],
        scratch: &mut MlpScratch<H1, H2>,
        q: &mut QScratch<I, H1, H2>,
        out: &mut [f32; O],
    ) {
        match self {
            Self::F32(m) => m.forward_into(x, scratch, out),
            Self::Int8(m) => m.forward_into(x, scratch, q, out),
        }
    }
}

pub mod activation;
mod dense;
pub mod kernel;
mod mlp;
mod normalize;
pub mod quant;

pub use dense::Dense;
pub use mlp::{Mlp, MlpParams, MlpScratch, ShapeError};
pub use normalize::{ObsNormalizer, normalize_slices, normalize_value};
pub use quant::{QDense, QMlp, QScratch};
