//! The baselines' section of the settings (`[baselines]`) and what `--method` trains.

use serde::{Deserialize, Serialize};

use super::{ConfigError, check, positive};

/// What `dcil train --method` trains.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Divide & Conquer Imitation Learning.
    #[default]
    Dcil,
    /// Behavioural cloning: actions regressed on the demonstration's states.
    Bc,
    /// Backplay: resets moving back from the demonstration's end, reward at its end.
    Backplay,
    /// Primal Wasserstein imitation learning: a reward from a greedy coupling of the agent's
    /// and the demonstration's state-action pairs.
    Pwil,
}

impl Method {
    /// Every method, in the paper's order.
    pub const ALL: [Self; 4] = [Self::Dcil, Self::Bc, Self::Backplay, Self::Pwil];

    /// The name on the command line and in tables.
    pub fn name(self) -> &'static str {
        match self {
            Self::Dcil => "dcil",
            Self::Bc => "bc",
            Self::Backplay => "backplay",
            Self::Pwil => "pwil",
        }
    }

    /// Whether it needs the demonstration's actions (BC and PWIL imitate state-action pairs).
    pub fn needs_actions(self) -> bool {
        matches!(self, Self::Bc | Self::Pwil)
    }
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| format!("unknown method {s:?} (dcil, bc, backplay, pwil)"))
    }
}

/// The baselines' settings (the SAC settings, step budget and evaluation period are DCIL's:
/// `[sac]`, `dcil.max_steps`, `dcil.eval_every`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BaselineConfig {
    /// Behavioural cloning.
    pub bc: BcConfig,
    /// Backplay.
    pub backplay: BackplayConfig,
    /// PWIL.
    pub pwil: PwilConfig,
}

/// The regression.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BcConfig {
    /// Full-batch Adam steps.
    pub epochs: u32,
    /// Adam's learning rate.
    pub lr: f32,
}

impl Default for BcConfig {
    fn default() -> Self {
        Self {
            epochs: 2_000,
            lr: 1e-3,
        }
    }
}

/// Backplay's schedule.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BackplayConfig {
    /// Demonstration states the window moves back by, and its width: starts are drawn
    /// uniformly from the `step_states` states from the window's first on (20: 2.0 of arc on
    /// the maze, one DCIL skill).
    pub step_states: usize,
    /// The window moves back when the success ratio of its last `window` rollouts reaches this.
    pub advance_at: f32,
    /// Rollouts the success ratio is measured over.
    pub window: usize,
}

impl Default for BackplayConfig {
    fn default() -> Self {
        Self {
            step_states: 20,
            advance_at: 0.5,
            window: 20,
        }
    }
}

/// PWIL's reward.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PwilConfig {
    /// The reward's scale α (the authors': 5).
    pub alpha: f32,
    /// The reward's sharpness β (the authors': 5).
    pub beta: f32,
}

impl Default for PwilConfig {
    fn default() -> Self {
        Self {
            alpha: 5.0,
            beta: 5.0,
        }
    }
}

impl BaselineConfig {
    /// Refuses a baselines section no run can use, naming the key.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let b = self;
        check(
            "baselines.bc.epochs",
            b.bc.epochs,
            |&e| e >= 1,
            "must be at least 1",
        )?;
        check(
            "baselines.bc.lr",
            b.bc.lr,
            |l| *l > 0.0 && *l < 1.0,
            "must be in (0, 1)",
        )?;
        check(
            "baselines.backplay.step_states",
            b.backplay.step_states,
            |&n| n >= 1,
            "must be at least 1",
        )?;
        check(
            "baselines.backplay.advance_at",
            b.backplay.advance_at,
            |r| *r > 0.0 && *r <= 1.0,
            "must be in (0, 1]",
        )?;
        check(
            "baselines.backplay.window",
            b.backplay.window,
            |&n| (1..=100_000).contains(&n),
            "must be in 1..=100000",
        )?;
        check(
            "baselines.pwil.alpha",
            b.pwil.alpha,
            positive,
            "must be positive",
        )?;
        check(
            "baselines.pwil.beta",
            b.pwil.beta,
            positive,
            "must be positive",
        )?;
        Ok(())
    }
}
