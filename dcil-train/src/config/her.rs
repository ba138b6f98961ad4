//! Hindsight relabelling's section of the settings (`[her]`): how batches are drawn.

use super::{ConfigError, check};

/// How batches are drawn.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HerConfig {
    /// Fraction of each batch relabelled with a future achieved goal (the paper: 0.5).
    pub relabel_fraction: f32,
    /// Reward of a success transition (others get 0).
    pub success_reward: f32,
    /// Treat time-limit truncations as terminal (the reference's HEAD) instead of bootstrapping.
    pub terminal_timeouts: bool,
    /// A 'future' goal within the transition's own success radius of its real goal is replaced
    /// by the real goal. Such a goal says nothing new (the episode reached the real goal there),
    /// and relabelled it would teach the critic a plain success reward right next to a goal
    /// whose real success earns DCIL's chaining bonus.
    pub snap_to_real_goal: bool,
}

impl Default for HerConfig {
    fn default() -> Self {
        Self {
            relabel_fraction: 0.5,
            success_reward: 1.0,
            terminal_timeouts: false,
            snap_to_real_goal: true,
        }
    }
}

impl HerConfig {
    /// Refuses a HER section no run can use, naming the key.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let h = self;
        check(
            "her.relabel_fraction",
            h.relabel_fraction,
            |f| (0.0..=1.0).contains(f),
            "must be in [0, 1]",
        )?;
        check(
            "her.success_reward",
            h.success_reward,
            |r| r.is_finite(),
            "must be finite",
        )?;
        Ok(())
    }
}
