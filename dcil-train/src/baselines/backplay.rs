//! Backplay (Resnick et al. 2018; Salimans & Chen 2018, the robustification of Go-Explore):
//! one policy, rewarded only at the demonstration's last goal, trained from demonstration
//! states drawn from a window that moves back along the demonstration each time the policy
//! succeeds often enough from it.

use std::collections::VecDeque;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::{BaselineRun, EvalPoint, Learner, Step, Tally, rollout};
use crate::config::TrainConfig;
use crate::env::GoalEnv;
use crate::rng::below;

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

/// Trains Backplay on the demonstration `states` in `env`; `progress` sees every evaluation and returns false to stop
/// (`max_zone`: the zones gained from the window's first state).
pub fn train<E, const S: usize, const G: usize, const A: usize>(
    env: &mut E,
    states: &[[f32; S]],
    config: &TrainConfig,
    mut progress: impl FnMut(&EvalPoint) -> bool,
) -> BaselineRun
where
    E: GoalEnv<S, G, A>,
{
    let t0 = Instant::now();
    let (bp, cfg) = (&config.baselines.backplay, &config.dcil);
    let n = states.len();
    let last = n.saturating_sub(1);
    let goal = env.goal_space().project(&states[last]);
    let eps = config.skills.eps_success;
    let width = bp.step_states.max(1);
    let mut learner =
        Learner::<S, A>::new(&config.sac, E::POLICY_HIDDEN, config.seed, cfg.norm_clip);
    let mut first = last.saturating_sub(width);
    let mut results: VecDeque<bool> = VecDeque::new();
    let mut run = BaselineRun::empty();
    let mut tally = Tally::default();
    // A rollout: its start index, steps so far, budget.
    let begin = |env: &mut E, first: usize, rng: &mut rand_xoshiro::Xoshiro256PlusPlus| {
        let span = (last - first).clamp(1, width);
        let i = first + below(rng, span);
        env.reset_to(&states[i]);
        config.skills.budget(last - i)
    };
    let mut t_max = begin(env, first, &mut learner.rng);
    let mut t = 0u32;
    let mut step = 0u64;
    while step < cfg.max_steps {
        step += 1;
        let s = *env.state();
        let a = learner.act(&s, step);
        env.step(&env.action_bounds().scale(&a));
        t += 1;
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
        if reached || t >= t_max {
            tally.record(reached);
            if results.len() == bp.window.max(1) {
                results.pop_front();
            }
            results.push_back(reached);
            let ratio = results.iter().filter(|r| **r).count() as f32 / results.len() as f32;
            if first > 0 && results.len() == bp.window.max(1) && ratio >= bp.advance_at {
                first = first.saturating_sub(width);
                results.clear();
            }
            t = 0;
            t_max = begin(env, first, &mut learner.rng);
        }
        if !learner.learn(step) {
            run.diverged = true;
            break;
        }
        if step.is_multiple_of(cfg.eval_every.max(1)) {
            let t_eval = config.skills.budget(last - first);
            let (best, done, zone0) = rollout(env, &states[first], t_eval, &goal, eps, |s| {
                learner.act_deterministic(s)
            });
            let p = tally.evaluation(
                step,
                t0,
                best.saturating_sub(zone0),
                done,
                first == 0,
                learner.last,
            );
            let go_on = progress(&p);
            run.evals.push(p);
            run.window_starts.push(first);
            if !go_on {
                break;
            }
            t = 0;
            t_max = begin(env, first, &mut learner.rng);
            if p.chain_success && run.first_success.is_none() {
                run.first_success = Some(step);
                if cfg.early_stop {
                    break;
                }
            }
        }
    }
    run.env_steps = step;
    run.wall_seconds = t0.elapsed().as_secs_f64();
    run
}
