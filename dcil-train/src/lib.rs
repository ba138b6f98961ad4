#![allow(
    clippy::needless_range_loop,
    reason = "numeric loops index several parallel buffers by the same row"
)]
//! # dcil-train
//!
//! The trainer: seeded, deterministic, allocation-free in its inner loops. In pipeline order:
//!
//! - [`config`]: the one training configuration (every setting, in sections).
//! - [`demo`]: state-only demonstrations and their files (CSV, JSON, `.npy`).
//! - [`skills`]: the "divide" step, equal-arc-length skills with budgets.
//! - [`run`]: the protocol every trainer follows (evaluations, pauses, checkpoints).
//! - [`dcil`]: the "conquer" step, DCIL's training loop.
//! - [`chain_eval`]: the chained evaluation, of the trainer's policy or of a loaded blob.
//! - [`noise`]: the noise model chains are measured (and trained) under.
//! - [`export`]: the trained actor, normaliser and skills as a dcil-core policy blob.
//! - [`quant`]: the actor's post-training int8 quantisation, for an int8 blob.
//! - [`baselines`]: the paper's baselines on the same engine: BC, Backplay, PWIL.
//! - [`her_train`]: goal-conditioned SAC + HER on random goals (the engine's own test task).
//!
//! The pieces beneath them:
//!
//! - [`nn`]: trainable MLPs (batched forward/backward on matrixmultiply's GEMM), Adam, Polyak.
//! - [`sac`]: Soft Actor-Critic with a squashed Gaussian actor, twin critics and target critics.
//! - [`replay`]: an episode-aware replay buffer with HER 'future' relabelling.
//! - [`codec`]: how `(state, goal)` becomes the networks' normalised input.
//! - [`env`](mod@env): what an environment gives the trainer (environments are crates of their own).
//! - [`norm`]: running observation normalisation, frozen into dcil-core's normaliser on export.
//! - [`rng`]: the seeded random draws everything uses.

pub mod baselines;
pub mod chain_eval;
pub mod checkpoint;
pub mod codec;
pub mod config;
pub mod dcil;
pub mod demo;
pub mod env;
pub mod export;
pub mod her_train;
pub mod nn;
pub mod noise;
pub mod norm;
pub mod quant;
pub mod replay;
pub mod rng;
pub mod run;
pub mod sac;
pub mod skills;
