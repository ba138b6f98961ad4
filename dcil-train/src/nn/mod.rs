//! Trainable MLPs: batched forward and backward passes on row-major buffers, Adam, Polyak.
//!
//! Parameters are one flat vector per network in dcil-core's order (per layer: weights
//! `out × in` row-major, then biases), so export is a copy and the single-sample path can call
//! dcil-core's kernels on the same memory.

mod adam;
mod direct;
pub mod gemm;
mod mlp;

pub use adam::Adam;
pub use mlp::{Mlp, MlpWork, polyak};
