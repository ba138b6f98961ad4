use heapless::{String, Vec};
use serde::{Deserialize, Serialize};

use super::{LoadError, MAX_ACTION, MAX_GOAL, MAX_INPUT, MAX_REV_LEN, MAX_SKILLS, MAX_STATE};
use crate::goal::{GoalDim, GoalEncoding};

/// Layer sizes: input `state + goal`, two hidden layers, `action` outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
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

    /// Number of f32 weights, order w1 b1 w2 b2 w3 b3.
    pub fn param_count(&self) -> usize {
        let (i, h1, h2, o) = (
            self.input(),
            usize::from(self.hidden[0]),
            usize::from(self.hidden[1]),
            usize::from(self.action),
        );
        i * h1 + h1 + h1 * h2 + h2 + h2 * o + o
    }
}

/// One skill as stored: goal, success radius, budget in control steps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SkillSpec {
    /// The skill-goal (G values).
    pub goal: Vec<f32, MAX_GOAL>,
    /// Success radius, finite and > 0.
    pub eps: f32,
    /// Budget, >= 1.
    pub budget: u32,
}

/// Where a blob came from: enough to rebuild it bit for bit.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Provenance {
    /// The training seed.
    pub seed: u64,
    /// A hash of the resolved training configuration.
    pub config_hash: u64,
    /// The code revision that trained it (for example a git commit), at most 40 bytes.
    pub code_rev: String<MAX_REV_LEN>,
}

/// Everything in a blob but the weights, in postcard field order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
    /// The demonstration's initial state (S values).
    pub initial_state: Vec<f32, MAX_STATE>,
    /// The skill table, in chain order (at least one).
    pub skills: Vec<SkillSpec, MAX_SKILLS>,
    /// Golden input: a raw `[state, goal]` vector (S + G values).
    pub golden_input: Vec<f32, MAX_INPUT>,
    /// The deterministic action the policy gives for the golden input (A values).
    pub golden_output: Vec<f32, MAX_ACTION>,
    /// Provenance.
    pub provenance: Provenance,
}

impl Meta {
    /// Checks every size against `arch` and every value against its range. Loading and
    /// encoding both run it, so no writer can produce a blob the loader refuses for these.
    pub fn validate(&self) -> Result<(), LoadError> {
        let a = &self.arch;
        let (s, g, i, n_a) = (
            usize::from(a.state),
            usize::from(a.goal),
            a.input(),
            usize::from(a.action),
        );
        for (what, expected, found) in [
            ("state dimension", s.clamp(1, MAX_STATE), s),
            ("goal dimension", g.clamp(1, MAX_GOAL), g),
            ("action dimension", n_a.clamp(1, MAX_ACTION), n_a),
            (
                "hidden width 1",
                usize::from(a.hidden[0]).max(1),
                usize::from(a.hidden[0]),
            ),
            (
                "hidden width 2",
                usize::from(a.hidden[1]).max(1),
                usize::from(a.hidden[1]),
            ),
            ("goal space", g, self.goal_space.len()),
            ("normaliser mean", i, self.norm_mean.len()),
            ("normaliser inv_std", i, self.norm_inv_std.len()),
            ("action low", n_a, self.action_low.len()),
            ("action high", n_a, self.action_high.len()),
            ("initial state", s, self.initial_state.len()),
            ("skills", self.skills.len().max(1), self.skills.len()),
            ("golden input", i, self.golden_input.len()),
            ("golden output", n_a, self.golden_output.len()),
        ] {
            if expected != found {
                return Err(LoadError::ShapeMismatch {
                    what,
                    expected,
                    found,
                });
            }
        }
        for (k, d) in self.goal_space.iter().enumerate() {
            if usize::from(d.index) >= s {
                return Err(LoadError::InvalidValue {
                    what: "goal space index",
                    index: k,
                });
            }
        }
        finite("normaliser mean", &self.norm_mean)?;
        finite("normaliser inv_std", &self.norm_inv_std)?;
        positive("normaliser inv_std", &self.norm_inv_std)?;
        finite("normaliser clip", &[self.norm_clip])?;
        positive("normaliser clip", &[self.norm_clip])?;
        finite("action low", &self.action_low)?;
        finite("action high", &self.action_high)?;
        for (k, (l, h)) in self.action_low.iter().zip(&self.action_high).enumerate() {
            if !(l < h && (h - l).is_finite()) {
                return Err(LoadError::InvalidValue {
                    what: "action bounds (low < high)",
                    index: k,
                });
            }
        }
        finite("initial state", &self.initial_state)?;
        for (k, sk) in self.skills.iter().enumerate() {
            if sk.goal.len() != g {
                return Err(LoadError::ShapeMismatch {
                    what: "skill goal",
                    expected: g,
                    found: sk.goal.len(),
                });
            }
            if !sk.goal.iter().all(|v| v.is_finite()) {
                return Err(LoadError::NonFinite {
                    what: "skill goal",
                    index: k,
                });
            }
            if !(sk.eps.is_finite() && sk.eps > 0.0) {
                return Err(LoadError::InvalidValue {
                    what: "skill eps (> 0)",
                    index: k,
                });
            }
            if sk.budget == 0 {
                return Err(LoadError::InvalidValue {
                    what: "skill budget (>= 1)",
                    index: k,
                });
            }
        }
        finite("golden input", &self.golden_input)?;
        finite("golden output", &self.golden_output)?;
        Ok(())
    }
}

/// The first non-finite value of `what`, as an error.
pub(crate) fn finite(what: &'static str, xs: &[f32]) -> Result<(), LoadError> {
    match xs.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(LoadError::NonFinite { what, index }),
        None => Ok(()),
    }
}

/// The first value of `what` that is not positive, as an error.
pub(crate) fn positive(what: &'static str, xs: &[f32]) -> Result<(), LoadError> {
    match xs.iter().position(|v| *v <= 0.0) {
        Some(index) => Err(LoadError::InvalidValue { what, index }),
        None => Ok(()),
    }
}
