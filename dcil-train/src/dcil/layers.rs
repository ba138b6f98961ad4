//! The layers around DCIL's step: the averaged actor and the best evaluated policy. Each is
//! called at the step's edges (after an update, around an evaluation, at a rollback, at the
//! end), never inside it; the checkpoint holds them as the run left them.

use serde::{Deserialize, Serialize};

use super::RunningNorm;
use crate::sac::Sac;

/// The averaged actor (`dcil.actor_ema`): what is evaluated, kept and exported in its place.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(super) struct ActorAverage {
    /// Its rate per update.
    rate: f32,
    /// Its parameters.
    params: Vec<f32>,
}

impl ActorAverage {
    /// An average at rate `rate` starting at `sac`'s actor (none at a rate of 0).
    pub(super) fn new(rate: f32, sac: &Sac) -> Option<Self> {
        (rate > 0.0).then(|| Self {
            rate,
            params: sac.actor().params().to_vec(),
        })
    }

    /// After an update: the average moves towards the actor.
    pub(super) fn track(&mut self, sac: &Sac) {
        for (e, p) in self.params.iter_mut().zip(sac.actor().params()) {
            *e += self.rate * (p - *e);
        }
    }

    /// Swaps the average and the actor's parameters (twice: back as they were).
    pub(super) fn swap(&mut self, sac: &mut Sac) {
        sac.actor_mut()
            .params_mut()
            .swap_with_slice(&mut self.params);
    }

    /// After a rollback to `good`: the average starts again at its actor.
    pub(super) fn restart(&mut self, good: &Sac) {
        self.params.copy_from_slice(good.actor().params());
    }

    /// At the end: the average becomes the actor.
    pub(super) fn install(&self, sac: &mut Sac) {
        sac.actor_mut().params_mut().copy_from_slice(&self.params);
    }
}

/// The best evaluated policy so far.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(super) struct Best {
    pub(super) skills_reached: usize,
    pub(super) env_steps: u64,
    pub(super) actor: Vec<f32>,
    pub(super) norm: RunningNorm,
}

impl Best {
    /// After an evaluation that reached `skills_reached` at `env_steps` with `sac`'s actor and
    /// `norm`: kept when it reached at least as many skills as the best so far.
    pub(super) fn consider(
        best: &mut Option<Self>,
        skills_reached: usize,
        env_steps: u64,
        sac: &Sac,
        norm: &RunningNorm,
    ) {
        if best
            .as_ref()
            .is_none_or(|b| skills_reached >= b.skills_reached)
        {
            *best = Some(Self {
                skills_reached,
                env_steps,
                actor: sac.actor().params().to_vec(),
                norm: norm.clone(),
            });
        }
    }
}

/// One robust measurement ([`DcilConfig::robust_runs`](super::DcilConfig::robust_runs)): strict
/// chains of the policy, and of its int8 form, under the noise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct RobustPoint {
    /// Env steps of training at the measurement.
    pub env_steps: u64,
    /// Noisy runs.
    pub runs: u32,
    /// Strict chains of the f32 policy.
    pub f32_strict: u32,
    /// Strict chains of its int8 form (None: not measured, or the actor cannot be quantised).
    pub int8_strict: Option<u32>,
}

impl RobustPoint {
    /// What the stop rule and the choice of policy rank by: the worse form's chains, then both
    /// together.
    pub fn score(&self) -> (u32, u32) {
        let q = self.int8_strict.unwrap_or(self.f32_strict);
        (self.f32_strict.min(q), self.f32_strict + q)
    }

    /// Whether it keeps `target` of its runs in both forms.
    pub fn meets(&self, target: f32) -> bool {
        f64::from(self.score().0) >= f64::from(target) * f64::from(self.runs)
    }
}

/// The most robust measured policy so far, with what its int8 form was calibrated on.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(super) struct RobustBest {
    pub(super) point: RobustPoint,
    pub(super) actor: Vec<f32>,
    pub(super) norm: RunningNorm,
    pub(super) calibration: Vec<f32>,
}

impl RobustBest {
    /// After a measurement: kept when it scores at least as well as the best so far (the
    /// latest on ties).
    pub(super) fn consider(
        best: &mut Option<Self>,
        point: RobustPoint,
        sac: &Sac,
        norm: &RunningNorm,
        calibration: Vec<f32>,
    ) {
        if best
            .as_ref()
            .is_none_or(|b| point.score() >= b.point.score())
        {
            *best = Some(Self {
                point,
                actor: sac.actor().params().to_vec(),
                norm: norm.clone(),
                calibration,
            });
        }
    }
}
