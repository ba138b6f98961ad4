//! The cut's section of the settings (`[skills]`): how a demonstration becomes skills.

use serde::{Deserialize, Serialize};

use super::{ConfigError, check, positive};

/// Parameters of the cut.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SkillCut {
    /// Arc length of a skill, ε_dist.
    pub eps_dist: f32,
    /// Budget slack β.
    pub beta: f32,
    /// Demonstration samples per env step (1: the reference code; 2: the paper in the maze).
    pub samples_per_step: f32,
    /// Success radius of each goal.
    pub eps_success: f32,
    /// Demonstration states a goal's flags must hold, from the goal's state on (1: any
    /// state; the demonstration's end always qualifies), and a flag change to end a skill.
    /// Goals without flags ignore it.
    #[serde(skip_serializing_if = "is_default_hold")]
    pub flag_hold: u32,
    /// The most a piece's demonstrated heading may turn (radians, the signed turns summed)
    /// before the piece ends, whatever its length: a hairpin becomes pieces whose goals pin
    /// the line through it. Infinite (the default): arc length alone, the paper's rule. Needs
    /// the state's heading coordinate ([`extract_turning`](crate::skills::extract_turning)).
    #[serde(skip_serializing_if = "is_no_turn_cut")]
    pub eps_turn: f32,
    /// Where a piece ends along the arc: at ε_dist (the paper), or one state past the first
    /// state beyond it (the reference code's loop).
    #[serde(skip_serializing_if = "is_at_length")]
    pub arc_end: ArcEnd,
}

/// Where a piece of the demonstration ends along its arc.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ArcEnd {
    /// At the first state whose accumulated arc reaches ε_dist (within a relative 1e-5): pieces
    /// of 0.1-spaced states at ε_dist 1.0 are 10 states, 1.0 of arc, as the paper says.
    #[default]
    AtLength,
    /// The reference code's loop (`clean_demonstration_trajectory`): one state past the first
    /// state whose accumulated arc exceeds ε_dist strictly (summed in f64), so 0.1-spaced
    /// pieces at ε_dist 1.0 are 11 or 12 states, 1.1–1.2 of arc, as the rounding of the sum
    /// falls.
    OnePast,
}

#[allow(
    clippy::trivially_copy_pass_by_ref,
    reason = "serde's skip_serializing_if signature"
)]
fn is_at_length(e: &ArcEnd) -> bool {
    crate::config::quiet() && *e == ArcEnd::AtLength
}

#[allow(
    clippy::trivially_copy_pass_by_ref,
    reason = "serde's skip_serializing_if signature"
)]
fn is_no_turn_cut(t: &f32) -> bool {
    crate::config::quiet() && *t == f32::INFINITY
}

/// Every flag change is an event (the cut every Fetch measurement so far was made with).
pub const DEFAULT_FLAG_HOLD: u32 = 1;

// Left out of the TOML at its default, so that settings written before it existed read the
// same (a sweep reuses a recorded run by its settings text).
#[allow(
    clippy::trivially_copy_pass_by_ref,
    reason = "serde's skip_serializing_if signature"
)]
fn is_default_hold(h: &u32) -> bool {
    crate::config::quiet() && *h == DEFAULT_FLAG_HOLD
}

impl SkillCut {
    /// The budget of a piece of `states` demonstration states: `max(1, ⌊β·states / samples per
    /// step⌋)` env steps.
    pub fn budget(&self, states: usize) -> u32 {
        ((self.beta * states as f32 / self.samples_per_step).floor() as u32).max(1)
    }
}

impl Default for SkillCut {
    /// Pieces of 2.0 of arc, where the paper cuts the maze every 1.0: a 2.0 piece leaves a
    /// skill room to turn the heading the previous one arrived with (the car turns on a 0.5
    /// radius). `docs/maze.md` and `docs/results.md` give the measurements.
    fn default() -> Self {
        Self {
            eps_dist: 2.0,
            beta: 1.25,
            samples_per_step: 1.0,
            eps_success: 0.1,
            flag_hold: DEFAULT_FLAG_HOLD,
            eps_turn: f32::INFINITY,
            arc_end: ArcEnd::AtLength,
        }
    }
}

impl SkillCut {
    /// Refuses a skills section no run can use, naming the key.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let k = self;
        check(
            "skills.eps_dist",
            k.eps_dist,
            positive,
            "must be a positive length",
        )?;
        check(
            "skills.eps_turn",
            k.eps_turn,
            |t| *t > 0.0,
            "must be a positive angle in radians, or inf (no turn cut)",
        )?;
        check("skills.beta", k.beta, positive, "must be positive")?;
        check(
            "skills.samples_per_step",
            k.samples_per_step,
            positive,
            "must be positive",
        )?;
        check(
            "skills.eps_success",
            k.eps_success,
            positive,
            "must be positive",
        )?;
        Ok(())
    }
}
