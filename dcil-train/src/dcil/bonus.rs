//! The chaining bonus: the reward of a real success of a non-final skill.

use super::BonusForm;
use crate::codec::InputCodec;
use crate::norm::RunningNorm;
use crate::replay::{HerConfig, RawBatch};
use crate::sac::{Batch, Sac};
use dcil_core::Skill;

/// Buffers of the chaining bonus.
#[derive(Debug)]
pub(super) struct BonusWork {
    rows: Vec<usize>,
    obs: Vec<f32>,
    demo_obs: Vec<f32>,
    v: Vec<f32>,
    v_demo: Vec<f32>,
    x: Vec<f32>,
}

impl BonusWork {
    pub(super) fn new(n: usize, od: usize) -> Self {
        Self {
            rows: Vec::with_capacity(n),
            obs: vec![0.0; n * od],
            demo_obs: vec![0.0; n * od],
            v: vec![0.0; n],
            v_demo: vec![0.0; n],
            x: vec![0.0; od],
        }
    }

    /// Replaces the reward of real (not relabelled) successes of non-final skills.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn apply<const S: usize, const G: usize, const A: usize>(
        &mut self,
        bonus: BonusForm,
        her: &HerConfig,
        raw: &RawBatch<S, G, A>,
        skills: &[Skill<S, G>],
        codec: &InputCodec<S, G>,
        norm: &RunningNorm,
        sac: &mut Sac,
        batch: &mut Batch,
    ) {
        let od = S + G;
        self.rows.clear();
        for i in 0..raw.len() {
            let k = usize::from(raw.tag[i]);
            if raw.success[i] && !raw.relabelled[i] && k + 1 < skills.len() {
                let m = self.rows.len();
                let next = &skills[k + 1];
                codec.write(&raw.next_state[i], &next.goal, &mut self.x);
                norm.normalize(&self.x, &mut self.obs[m * od..(m + 1) * od]);
                if bonus == BonusForm::Bounded {
                    codec.write(&next.start, &next.goal, &mut self.x);
                    norm.normalize(&self.x, &mut self.demo_obs[m * od..(m + 1) * od]);
                }
                self.rows.push(i);
            }
        }
        let m = self.rows.len();
        if m == 0 {
            return;
        }
        sac.target_value(&self.obs, m, &mut self.v);
        if bonus == BonusForm::Bounded {
            sac.target_value(&self.demo_obs, m, &mut self.v_demo);
        }
        for (j, &i) in self.rows.iter().enumerate() {
            batch.rew[i] = match bonus {
                BonusForm::Paper => 1.0 + self.v[j],
                BonusForm::Bounded => {
                    her.success_reward + 1.0 + libm::tanhf(self.v[j] - self.v_demo[j])
                }
            };
        }
    }
}
