#![allow(
    clippy::needless_range_loop,
    reason = "numeric loops index several parallel buffers by the same row"
)]
//! # dcil-train
//!
//! The trainer: seeded, deterministic, allocation-free in its inner loops.
//!
//! - [`nn`]: trainable MLPs (batched forward/backward on matrixmultiply's GEMM), Adam, Polyak.
//! - [`sac`]: Soft Actor-Critic with a squashed Gaussian actor, twin critics and target critics.
//! - [`replay`]: an episode-aware replay buffer with HER 'future' relabelling.
//! - [`env`]: the goal-conditioned environment trait and the environments.
//! - [`norm`]: running observation normalisation, frozen into dcil-core's normaliser on export.
//! - [`rng`]: the seeded random draws everything uses.

pub mod dcil;
pub mod demo;
pub mod env;
pub mod export;
pub mod her_train;
pub mod nn;
pub mod norm;
pub mod replay;
pub mod rng;
pub mod sac;
pub mod skills;
