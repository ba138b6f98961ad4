//! One integration binary; each module says what goes in it.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

/// The paper's baselines (BC, Backplay, PWIL) on the maze.
mod baselines;
/// Property tests of the skill-chain state machine.
mod chain_props;
/// DCIL end to end on the Dubins maze: training, export, replay of the blob.
mod dcil_maze;
/// The policy blob: round trips and every way a blob is refused.
mod format;
/// Fixed networks whose outputs are pinned as f32 bit patterns.
mod golden;
/// The quadrotor (the third environment): training, the committed policy in the loop.
mod quad;
/// The controller: safety layer, property tests, simulation in the loop.
mod runtime;
