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
//! bit for bit.

pub mod activation;
mod dense;
pub mod kernel;
mod mlp;
mod normalize;

pub use dense::Dense;
pub use mlp::{Mlp, MlpParams, MlpScratch, ShapeError};
pub use normalize::{ObsNormalizer, normalize_slices, normalize_value};
