//! Seeded random draws. Every random number of the trainer comes from a generator passed in,
//! and transcendental functions come from libm, so the same seed gives the same bits on any
//! machine with the same SIMD kernels. The draws are dcil-core's, which the runtime's degraded
//! sensor shares.

pub use dcil_core::rng::{below, fill_normal, uniform_f32};
