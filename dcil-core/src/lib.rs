#![no_std]
#![deny(unsafe_code)]
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]
#![cfg_attr(not(test), deny(clippy::indexing_slicing))]
//! # dcil-core
//!
//! The one definition of a dcil policy, shared by the trainer (`dcil-train`), the controller
//! (`dcil-runtime`) and the firmware. No `std`, no `alloc`, and no `unsafe` but the int8
//! kernel's DSP instructions on Cortex-M4/M7 (`nn::quant`, register-only inline assembly).
//!
//! Layers, in dependency order:
//!
//! - [`nn`]: fixed-size dense layers and MLPs (sizes in the type), the observation normaliser
//!   and the arithmetic kernels every other crate reuses, so host and device agree bit for bit.
//! - [`goal`]: the goal projection p_G (state → goal), the goal distance and the success test.
//! - [`policy`]: the goal-conditioned policy: normalise → MLP → tanh → scale to the action bounds
//!   (SAC's deterministic action).
//! - [`skill`]: skills (start, goal, radius, budget) and the table a chain runs.
//! - [`chain`]: the skill-chain state machine that runs the skills one after the other.
//! - [`format`]: the versioned, CRC-protected policy blob (`docs/format.md`).
//!
//! ## Panic contract
//! Nothing in this crate panics on any input. Constructors and the blob loader validate once and
//! return typed errors; after that, inference and the chain cannot fail. Non-finite inputs to
//! inference are sanitised as documented on [`nn::ObsNormalizer::normalize_into`] and
//! [`policy::ActionBounds::squash`].

pub mod chain;
pub mod format;
pub mod goal;
pub mod nn;
pub mod policy;
pub mod rng;
pub mod skill;

pub use chain::{ChainEvent, ChainState, Recovery, SkillChain, Step, TimeoutRule};
pub use goal::{GoalDim, GoalEncoding, GoalKind, GoalSpace};
pub use nn::{Actor, Dense, Mlp, MlpParams, MlpScratch, ObsNormalizer, QMlp};
pub use policy::{ActionBounds, GoalPolicy, PolicyScratch};
pub use skill::{MAX_BUDGET, Skill, SkillTable};
