//! PWIL (Dadashi et al. 2021, "Primal Wasserstein Imitation Learning"): episodes from the one
//! reset state (the demonstration's start) of a fixed length T; each agent step is coupled
//! greedily to the nearest demonstration state-action pairs whose weight is not yet used (the
//! agent's steps weigh 1/T each, the demonstration's pairs 1/D), and its reward is
//! `α exp(−β T c / √(|S| + |A|))` with `c` the coupling's cost of the step, distances taken
//! between pairs standardised by the demonstration's spread.

use crate::run::Limits;
use serde::{Deserialize, Serialize};

pub use crate::config::baselines::PwilConfig;

use super::{Baseline, BaselineRun, DemoPairs, EvalPoint, Parts, Step, rollout};
use crate::checkpoint::CheckpointError;
use crate::config::TrainConfig;
use crate::env::GoalEnv;
use crate::run::{Flow, Stop};

/// The demonstration as weighted atoms in the standardised state-action space.
#[derive(Debug, Clone)]
pub struct Coupling {
    atoms: Vec<Vec<f32>>,
    /// Per dimension: the demonstration's mean and 1 / std (1 where it does not vary).
    mean: Vec<f32>,
    inv_std: Vec<f32>,
    /// The weight left of each atom this episode.
    left: Vec<f64>,
    /// The weight of one agent step (1/T).
    step_weight: f64,
    scale: f32,
    alpha: f32,
}

impl Coupling {
    /// The demonstration's pairs against episodes of `horizon` steps.
    pub fn new<const S: usize, const A: usize>(
        demo: &DemoPairs<'_, S, A>,
        horizon: u32,
        cfg: &PwilConfig,
    ) -> Self {
        let d = S + A;
        let raw: Vec<Vec<f32>> = demo
            .states
            .iter()
            .zip(demo.actions)
            .map(|(s, a)| s.iter().chain(a).copied().collect())
            .collect();
        let m = raw.len().max(1) as f64;
        let rows: Vec<&[f32]> = raw.iter().map(Vec::as_slice).collect();
        let (mean, inv_std) = super::standardisation(&rows, d);
        let atoms = raw
            .iter()
            .map(|x| (0..d).map(|k| (x[k] - mean[k]) * inv_std[k]).collect())
            .collect();
        let horizon = horizon.max(1);
        Self {
            atoms,
            mean,
            inv_std,
            left: vec![1.0 / m; raw.len()],
            step_weight: 1.0 / f64::from(horizon),
            scale: cfg.beta * horizon as f32 / (d as f32).sqrt(),
            alpha: cfg.alpha,
        }
    }

    /// A new episode: every atom's weight back.
    pub fn reset(&mut self) {
        let m = self.atoms.len().max(1) as f64;
        self.left.iter_mut().for_each(|w| *w = 1.0 / m);
    }

    /// The reward of the agent's step `(state, action)`, using up the weight it is coupled to.
    pub fn reward<const S: usize, const A: usize>(
        &mut self,
        state: &[f32; S],
        action: &[f32; A],
    ) -> f32 {
        let x: Vec<f32> = state
            .iter()
            .chain(action)
            .enumerate()
            .map(|(k, v)| (v - self.mean[k]) * self.inv_std[k])
            .collect();
        let mut weight = self.step_weight;
        let mut cost = 0.0f64;
        while weight > 1e-15 {
            // The nearest atom with weight left (the first of equals).
            let mut best: Option<(usize, f32)> = None;
            for (j, a) in self.atoms.iter().enumerate() {
                if self.left[j] <= 1e-15 {
                    continue;
                }
                let d2: f32 = a.iter().zip(&x).map(|(p, q)| (p - q) * (p - q)).sum();
                if best.is_none_or(|(_, b)| d2 < b) {
                    best = Some((j, d2));
                }
            }
            let Some((j, d2)) = best else { break };
            let used = weight.min(self.left[j]);
            cost += used * f64::from(d2.sqrt());
            weight -= used;
            self.left[j] -= used;
        }
        self.alpha * (-self.scale * cost as f32).exp()
    }
}

/// A PWIL run in progress (see [`super::Resumable`]).
pub type Pwil<const S: usize, const A: usize> = Baseline<S, A, Place>;

/// Where PWIL is in its episode (its checkpoint's part beside the learner's; the coupling is
/// the demonstration's with every weight back at the start of an episode, the only place a
/// run pauses).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Place {
    /// The current episode's steps, and whether it has reached the last goal.
    t: u32,
    reached_any: bool,
    /// The next step starts an episode (after an evaluation, an episode's end, and at the
    /// start).
    new_episode: bool,
}

impl<const S: usize, const A: usize> Pwil<S, A> {
    /// A fresh run in environments like `env`.
    pub fn new<E, const G: usize>(_env: &E, config: &TrainConfig) -> Self
    where
        E: GoalEnv<S, G, A>,
    {
        let place = Place {
            t: 0,
            reached_any: false,
            new_episode: true,
        };
        Self::fresh::<E, G>(config, place)
    }

    /// The run in checkpoint `bytes`, made with the same `config`.
    pub fn resume(bytes: &[u8], config: &TrainConfig) -> Result<Self, CheckpointError> {
        let p = Self::open(bytes, config)?;
        if !p.st.pos.new_episode {
            return Err(CheckpointError::Decode(
                "paused inside an episode, which a PWIL run never is".into(),
            ));
        }
        Ok(p)
    }

    /// Trains on `demo` in `env` until the budget, early stop, divergence or a [`Flow::Pause`]
    /// from `on_eval` (`max_zone`: the highest zone of a rollout from the demonstration's
    /// start).
    pub fn run<E, const G: usize>(
        &mut self,
        env: &mut E,
        demo: &DemoPairs<'_, S, A>,
        mut on_eval: impl FnMut(&EvalPoint) -> Flow,
    ) -> Stop
    where
        E: GoalEnv<S, G, A>,
    {
        // The run's own settings (a copy, so that the loop can borrow the run).
        let config = &self.config.clone();
        let limits = Limits::of(config);
        let states = demo.states;
        let last = states.len().saturating_sub(1);
        let goal = env.goal_space().project(&states[last]);
        let eps = config.skills.eps_success;
        let horizon = config.skills.budget(last);
        // The coupling compares env-unit actions with the policy's, in [−1, 1]: the
        // demonstration's actions are mapped back through the bounds.
        let unit: Vec<[f32; A]> = demo
            .actions
            .iter()
            .map(|a| super::to_unit(env.action_bounds(), a))
            .collect();
        let pairs = DemoPairs {
            states,
            actions: &unit,
        };
        let mut coupling = Coupling::new(&pairs, horizon, &config.baselines.pwil);
        let t0 = self.t0;
        let Parts { learner, rec, pos } = &mut self.st;
        while !rec.finished && rec.step < limits.max_steps {
            if pos.new_episode {
                (pos.t, pos.reached_any) = (0, false);
                coupling.reset();
                env.reset_to(&states[0]);
                pos.new_episode = false;
            }
            rec.step += 1;
            let step = rec.step;
            let s = *env.state();
            let a = learner.act(&s, step);
            let reward = coupling.reward(&s, &a);
            env.step(&env.action_bounds().scale(&a));
            pos.t += 1;
            pos.reached_any |= env.goal_space().reached(&env.achieved(), &goal, eps);
            // Episodes end at the time limit only: a truncation, bootstrapped.
            learner.push(Step {
                state: s,
                action: a,
                reward,
                next_state: *env.state(),
                terminal: false,
            });
            if pos.t >= horizon {
                rec.tally.record(pos.reached_any);
                pos.new_episode = true;
            }
            if !learner.learn(step) {
                (rec.diverged, rec.finished) = (true, true);
                break;
            }
            if limits.evaluates_at(step) {
                let (best, done, _) = rollout(env, &states[0], horizon, &goal, eps, |s| {
                    learner.act_deterministic(s)
                });
                pos.new_episode = true;
                if rec.evaluate(t0, (best, done, true), learner.last, &limits, &mut on_eval) {
                    return Stop::Paused;
                }
            }
        }
        rec.finished = true;
        Stop::Finished
    }
}

/// Trains PWIL on the demonstration `demo` in `env` in one go; `progress` sees every
/// evaluation and returns false to stop there.
pub fn train<E, const S: usize, const G: usize, const A: usize>(
    env: &mut E,
    demo: &DemoPairs<'_, S, A>,
    config: &TrainConfig,
    mut progress: impl FnMut(&EvalPoint) -> bool,
) -> BaselineRun
where
    E: GoalEnv<S, G, A>,
{
    let mut p = Pwil::new(env, config);
    let _ = p.run(env, demo, |e| super::go_on(progress(e)));
    p.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pairs() -> (Vec<[f32; 2]>, Vec<[f32; 1]>) {
        let s = (0..10).map(|i| [i as f32, 0.5 * i as f32]).collect();
        let a = (0..10)
            .map(|i| [if i % 2 == 0 { 1.0 } else { -1.0 }])
            .collect();
        (s, a)
    }

    #[test]
    fn an_agent_on_the_demonstration_earns_alpha_each_step_and_one_off_it_less() {
        let (s, a) = pairs();
        let demo = DemoPairs {
            states: &s,
            actions: &a,
        };
        let cfg = PwilConfig::default();
        let mut c = Coupling::new(&demo, 10, &cfg);
        // Step by step on the demonstration: each step takes its own atom at distance 0.
        for i in 0..10 {
            let r = c.reward(&s[i], &a[i]);
            assert!((r - cfg.alpha).abs() < 1e-5, "step {i}: {r}");
        }
        // The weight is used up: the same pair again costs (nothing is left to couple to).
        c.reset();
        let near = c.reward(&s[0], &a[0]);
        let far = c.reward(&[50.0, 50.0], &[0.0]);
        assert!(far < near && far >= 0.0);
        // Staying at one state: its atom is used after one step, the next steps pay distance.
        c.reset();
        let first = c.reward(&s[3], &a[3]);
        let second = c.reward(&s[3], &a[3]);
        assert!(second < first, "{first} {second}");
    }
}
