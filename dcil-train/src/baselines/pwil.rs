//! PWIL (Dadashi et al. 2021, "Primal Wasserstein Imitation Learning"): episodes from the one
//! reset state (the demonstration's start) of a fixed length T; each agent step is coupled
//! greedily to the nearest demonstration state-action pairs whose weight is not yet used (the
//! agent's steps weigh 1/T each, the demonstration's pairs 1/D), and its reward is
//! `α exp(−β T c / √(|S| + |A|))` with `c` the coupling's cost of the step, distances taken
//! between pairs standardised by the demonstration's spread.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::{BaselineRun, DemoPairs, EvalPoint, Learner, Step, Tally, rollout};
use crate::config::TrainConfig;
use crate::env::GoalEnv;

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

/// Trains PWIL on the demonstration `demo` in `env`; `progress` sees every evaluation and returns false to stop
/// (`max_zone`: the highest zone of a rollout from the demonstration's start).
pub fn train<E, const S: usize, const G: usize, const A: usize>(
    env: &mut E,
    demo: &DemoPairs<'_, S, A>,
    config: &TrainConfig,
    mut progress: impl FnMut(&EvalPoint) -> bool,
) -> BaselineRun
where
    E: GoalEnv<S, G, A>,
{
    let t0 = Instant::now();
    let cfg = &config.dcil;
    let states = demo.states;
    let last = states.len().saturating_sub(1);
    let goal = env.goal_space().project(&states[last]);
    let eps = config.skills.eps_success;
    let horizon = config.skills.budget(last);
    // The coupling compares env-unit actions with the policy's, in [−1, 1]: the demonstration's
    // actions are mapped back through the bounds.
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
    let mut learner =
        Learner::<S, A>::new(&config.sac, E::POLICY_HIDDEN, config.seed, cfg.norm_clip);
    let mut run = BaselineRun::empty();
    let mut tally = Tally::default();
    env.reset_to(&states[0]);
    let (mut t, mut step) = (0u32, 0u64);
    let mut reached_any = false;
    while step < cfg.max_steps {
        step += 1;
        let s = *env.state();
        let a = learner.act(&s, step);
        let reward = coupling.reward(&s, &a);
        env.step(&env.action_bounds().scale(&a));
        t += 1;
        reached_any |= env.goal_space().reached(&env.achieved(), &goal, eps);
        // Episodes end at the time limit only: a truncation, bootstrapped.
        learner.push(Step {
            state: s,
            action: a,
            reward,
            next_state: *env.state(),
            terminal: false,
        });
        if t >= horizon {
            tally.record(reached_any);
            (t, reached_any) = (0, false);
            coupling.reset();
            env.reset_to(&states[0]);
        }
        if !learner.learn(step) {
            run.diverged = true;
            break;
        }
        if step.is_multiple_of(cfg.eval_every.max(1)) {
            let (best, done, _) = rollout(env, &states[0], horizon, &goal, eps, |s| {
                learner.act_deterministic(s)
            });
            let p = tally.evaluation(step, t0, best, done, true, learner.last);
            let go_on = progress(&p);
            run.evals.push(p);
            if !go_on {
                break;
            }
            (t, reached_any) = (0, false);
            coupling.reset();
            env.reset_to(&states[0]);
            if done && run.first_success.is_none() {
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
