//! What the encoder writes: the metadata as a postcard-serialised value. Reading goes through
//! the one decoder, [`MetaView`](super::MetaView), which `encode_into` also runs on what it
//! wrote.

use heapless::{String, Vec};
use serde::Serialize;

use super::{MAX_ACTION, MAX_GOAL, MAX_INPUT, MAX_REV_LEN, MAX_SKILLS, MAX_STATE};
use crate::goal::{GoalDim, GoalEncoding};

/// Layer sizes: input `state + goal`, two hidden layers, `action` outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Arch {
    /// State dimension S.
    pub state: u16,
    /// Goal dimension G.
    pub goal: u16,
    /// Hidden layer widths H1, H2.
    pub hidden: [u16; 2],
    /// Action dimension A.
    pub action: u16,
}

impl Arch {
    /// Policy input width S + G.
    pub fn input(&self) -> usize {
        usize::from(self.state) + usize::from(self.goal)
    }

    /// Number of f32 weights, order w1 b1 w2 b2 w3 b3 (saturating: no real blob is near
    /// `usize::MAX`, and a forged size must not wrap on a 32-bit target).
    pub fn param_count(&self) -> usize {
        let (i, h1, h2, o) = (
            self.input(),
            usize::from(self.hidden[0]),
            usize::from(self.hidden[1]),
            usize::from(self.action),
        );
        let layer = |fan_in: usize, out: usize| fan_in.saturating_mul(out).saturating_add(out);
        layer(i, h1)
            .saturating_add(layer(h1, h2))
            .saturating_add(layer(h2, o))
    }
}

/// One skill as written: start, goal, success radius, budget in control steps.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SkillSpec {
    /// Where the skill starts (S values).
    pub start: Vec<f32, MAX_STATE>,
    /// The skill-goal (G values).
    pub goal: Vec<f32, MAX_GOAL>,
    /// Success radius, finite and > 0.
    pub eps: f32,
    /// Budget, >= 1.
    pub budget: u32,
}

/// Where a blob came from: enough to rebuild it bit for bit.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Provenance {
    /// The training seed.
    pub seed: u64,
    /// A hash of the resolved training configuration.
    pub config_hash: u64,
    /// The code revision that trained it (for example a git commit), at most 40 bytes.
    pub code_rev: String<MAX_REV_LEN>,
}

/// Everything in a blob but the weights, in postcard field order. A chained run starts at
/// skill 0's start.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Meta {
    /// Layer sizes.
    pub arch: Arch,
    /// The goal projection (G entries).
    pub goal_space: Vec<GoalDim, MAX_GOAL>,
    /// How the goal enters the policy input.
    pub goal_encoding: GoalEncoding,
    /// Normaliser mean (S + G values).
    pub norm_mean: Vec<f32, MAX_INPUT>,
    /// Normaliser inverse standard deviation (S + G values, > 0).
    pub norm_inv_std: Vec<f32, MAX_INPUT>,
    /// Normaliser clip (> 0, finite).
    pub norm_clip: f32,
    /// Action lower bounds (A values).
    pub action_low: Vec<f32, MAX_ACTION>,
    /// Action upper bounds (A values, each > its lower bound).
    pub action_high: Vec<f32, MAX_ACTION>,
    /// The skill table, in chain order (at least one).
    pub skills: Vec<SkillSpec, MAX_SKILLS>,
    /// Golden input: a raw `[state, goal]` vector (S + G values).
    pub golden_input: Vec<f32, MAX_INPUT>,
    /// The deterministic action the policy gives for the golden input (A values).
    pub golden_output: Vec<f32, MAX_ACTION>,
    /// Provenance.
    pub provenance: Provenance,
}
