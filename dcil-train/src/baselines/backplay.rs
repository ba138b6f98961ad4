//! Backplay (Resnick et al. 2018; Salimans & Chen 2018, the robustification of Go-Explore):
//! one policy, rewarded only at the demonstration's last goal, trained from demonstration
//! states drawn from a window that moves back along the demonstration each time the policy
//! succeeds often enough from it.

use crate::run::Limits;
use std::collections::VecDeque;

pub use crate::config::baselines::BackplayConfig;

use serde::{Deserialize, Serialize};

use super::{Baseline, BaselineRun, EvalPoint, Parts, Step, rollout};
use crate::checkpoint::CheckpointError;
use crate::config::TrainConfig;
use crate::env::GoalEnv;
use crate::rng::below;
use crate::run::{Flow, Stop};

/// A Backplay run in progress (see [`super::Resumable`]).
pub type Backplay<const S: usize, const A: usize> = Baseline<S, A, Place>;

/// Where Backplay is in its schedule and its rollout (its checkpoint's part beside the
/// learner's).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Place {
    /// The window's first demonstration state.
    first: usize,
    /// The outcomes of the last rollouts from the current window.
    results: VecDeque<bool>,
    /// The current rollout's steps and budget.
    t: u32,
    t_max: u32,
    /// The next step starts a rollout (after an evaluation, and at the start).
    new_rollout: bool,
}

impl<const S: usize, const A: usize> Backplay<S, A> {
    /// A fresh run on the demonstration `states` in environments like `env`.
    pub fn new<E, const G: usize>(_env: &E, states: &[[f32; S]], config: &TrainConfig) -> Self
    where
        E: GoalEnv<S, G, A>,
    {
        let last = states.len().saturating_sub(1);
        let width = config.baselines.backplay.step_states.max(1);
        let place = Place {
            first: last.saturating_sub(width),
            results: VecDeque::new(),
            t: 0,
            t_max: 0,
            new_rollout: true,
        };
        Self::fresh::<E, G>(config, place)
    }

    /// The run in checkpoint `bytes`, made with the same `config` for a demonstration of
    /// `demo_states` states.
    pub fn resume(
        bytes: &[u8],
        config: &TrainConfig,
        demo_states: usize,
    ) -> Result<Self, CheckpointError> {
        let b = Self::open(bytes, config)?;
        if b.st.pos.first >= demo_states.max(1) {
            return Err(CheckpointError::Decode(format!(
                "its window starts at state {}, the demonstration has {demo_states}",
                b.st.pos.first
            )));
        }
        Ok(b)
    }

    /// Trains on the demonstration `states` in `env` until the budget, early stop, divergence
    /// or a [`Flow::Pause`] from `on_eval` (`max_zone`: the zones gained from the window's first
    /// state).
    pub fn run<E, const G: usize>(
        &mut self,
        env: &mut E,
        states: &[[f32; S]],
        mut on_eval: impl FnMut(&EvalPoint) -> Flow,
    ) -> Stop
    where
        E: GoalEnv<S, G, A>,
    {
        // The run's own settings (a copy, so that the loop can borrow the run).
        let config = &self.config.clone();
        let (bp, limits) = (&config.baselines.backplay, Limits::of(config));
        let last = states.len().saturating_sub(1);
        let goal = env.goal_space().project(&states[last]);
        let eps = config.skills.eps_success;
        let width = bp.step_states.max(1);
        let t0 = self.t0;
        let Parts { learner, rec, pos } = &mut self.st;
        // A rollout from a state of the window: its budget.
        let begin = |env: &mut E, first: usize, rng: &mut rand_xoshiro::Xoshiro256PlusPlus| {
            let span = (last - first).clamp(1, width);
            let i = first + below(rng, span);
            env.reset_to(&states[i]);
            config.skills.budget(last - i)
        };
        while !rec.finished && rec.step < limits.max_steps {
            if pos.new_rollout {
                (pos.t, pos.t_max) = (0, begin(env, pos.first, &mut learner.rng));
                pos.new_rollout = false;
            }
            rec.step += 1;
            let step = rec.step;
            let s = *env.state();
            let a = learner.act(&s, step);
            env.step(&env.action_bounds().scale(&a));
            pos.t += 1;
            let reached = env.goal_space().reached(&env.achieved(), &goal, eps);
            learner.push(Step {
                state: s,
                action: a,
                reward: if reached {
                    config.her.success_reward
                } else {
                    0.0
                },
                next_state: *env.state(),
                terminal: reached,
            });
            if reached || pos.t >= pos.t_max {
                rec.tally.record(reached);
                if pos.results.len() == bp.window.max(1) {
                    pos.results.pop_front();
                }
                pos.results.push_back(reached);
                let ratio =
                    pos.results.iter().filter(|r| **r).count() as f32 / pos.results.len() as f32;
                if pos.first > 0 && pos.results.len() == bp.window.max(1) && ratio >= bp.advance_at
                {
                    pos.first = pos.first.saturating_sub(width);
                    pos.results.clear();
                }
                // Now, not at the next step: the updates below draw from the same generator.
                (pos.t, pos.t_max) = (0, begin(env, pos.first, &mut learner.rng));
            }
            if !learner.learn(step) {
                (rec.diverged, rec.finished) = (true, true);
                break;
            }
            if limits.evaluates_at(step) {
                let t_eval = config.skills.budget(last - pos.first);
                let (best, done, zone0) =
                    rollout(env, &states[pos.first], t_eval, &goal, eps, |s| {
                        learner.act_deterministic(s)
                    });
                let measured = (best.saturating_sub(zone0), done, pos.first == 0);
                rec.window_starts.push(pos.first);
                pos.new_rollout = true;
                if rec.evaluate(t0, measured, learner.last, &limits, &mut on_eval) {
                    return Stop::Paused;
                }
            }
        }
        rec.finished = true;
        Stop::Finished
    }
}

/// Trains Backplay on the demonstration `states` in `env` in one go; `progress` sees every
/// evaluation and returns false to stop there.
pub fn train<E, const S: usize, const G: usize, const A: usize>(
    env: &mut E,
    states: &[[f32; S]],
    config: &TrainConfig,
    mut progress: impl FnMut(&EvalPoint) -> bool,
) -> BaselineRun
where
    E: GoalEnv<S, G, A>,
{
    let mut b = Backplay::new(env, states, config);
    let _ = b.run(env, states, |p| super::go_on(progress(p)));
    b.finish()
}
