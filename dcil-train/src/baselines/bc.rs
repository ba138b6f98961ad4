//! Behavioural cloning (Pomerleau 1991): the actions of a state-action demonstration regressed
//! on its states, then rolled out. It takes no env step to train; its progress is the one
//! rollout from the demonstration's start, drawn flat over the step axis.

use std::time::Instant;

pub use crate::config::baselines::BcConfig;

use rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use super::{BaselineRun, DemoPairs, EvalPoint, rollout, to_unit};
use crate::config::TrainConfig;
use crate::env::GoalEnv;
use crate::nn::{Adam, Mlp};
use crate::sac::UpdateStats;

/// A cloned policy: an MLP of the environment's deployed shape from standardised states to
/// tanh-squashed actions.
#[derive(Debug, Clone)]
pub struct Cloned {
    net: Mlp,
    mean: Vec<f32>,
    inv_std: Vec<f32>,
    /// The last epoch's mean squared error (in [−1, 1] action units).
    pub loss: f32,
}

impl Cloned {
    /// The action in [−1, 1] at `state`.
    pub fn act<const S: usize, const A: usize>(&self, state: &[f32; S]) -> [f32; A] {
        let x: Vec<f32> = (0..S)
            .map(|k| (state[k] - self.mean[k]) * self.inv_std[k])
            .collect();
        let mut out = [0.0f32; A];
        let mut scratch = [Vec::new(), Vec::new()];
        self.net.forward_one(&x, &mut out, &mut scratch);
        out.map(libm::tanhf)
    }
}

/// Regresses `demo`'s actions (in env units, mapped into [−1, 1] by `bounds`) on its states.
pub fn fit<const S: usize, const A: usize>(
    demo: &DemoPairs<'_, S, A>,
    bounds: &dcil_core::ActionBounds<A>,
    hidden: [usize; 2],
    cfg: &BcConfig,
    seed: u64,
) -> Cloned {
    let n = demo.actions.len().min(demo.states.len()).max(1);
    let rows: Vec<&[f32]> = demo.states[..n].iter().map(|s| s.as_slice()).collect();
    let (mean, inv_std) = super::standardisation(&rows, S);
    let mut x = vec![0.0f32; n * S];
    let mut y = vec![0.0f32; n * A];
    for i in 0..n.min(demo.actions.len()) {
        for k in 0..S {
            x[i * S + k] = (demo.states[i][k] - mean[k]) * inv_std[k];
        }
        y[i * A..(i + 1) * A].copy_from_slice(&to_unit(bounds, &demo.actions[i]));
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut net = Mlp::new(&[S, hidden[0], hidden[1], A], &mut rng);
    let mut adam = Adam::new(net.params().len(), cfg.lr);
    let mut work = net.work(n);
    let mut grads = vec![0.0f32; net.params().len()];
    let mut d_out = vec![0.0f32; n * A];
    let mut loss = f32::NAN;
    for _ in 0..cfg.epochs {
        net.forward(&x, n, &mut work);
        let mut sum = 0.0f64;
        for (i, (o, t)) in work.output().iter().zip(&y).enumerate() {
            let p = libm::tanhf(*o);
            let e = p - t;
            sum += f64::from(e * e);
            d_out[i] = 2.0 * e * (1.0 - p * p) / (n * A) as f32;
        }
        loss = (sum / (n * A) as f64) as f32;
        net.backward(&x, n, &mut work, &d_out, Some(&mut grads), None);
        adam.step(net.params_mut(), &grads);
    }
    Cloned {
        net,
        mean,
        inv_std,
        loss,
    }
}

/// Clones `demo` and rolls the clone out from its start for the demonstration's budget: one
/// evaluation at 0 env steps (`max_zone`: the highest zone reached).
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
    let states = demo.states;
    let last = states.len().saturating_sub(1);
    let goal = env.goal_space().project(&states[last]);
    let clone = fit(
        demo,
        env.action_bounds(),
        E::POLICY_HIDDEN,
        &config.baselines.bc,
        config.seed,
    );
    let horizon = config.skills.budget(last);
    let (best, done, _) = rollout(
        env,
        &states[0],
        horizon,
        &goal,
        config.skills.eps_success,
        |s| clone.act(s),
    );
    let p = EvalPoint {
        env_steps: 0,
        wall_seconds: t0.elapsed().as_secs_f64(),
        skills_reached: usize::from(done),
        max_zone: best,
        chain_success: done,
        chain_strict: done,
        train_success_rate: 0.0,
        last_update: UpdateStats {
            critic_loss: clone.loss,
            ..UpdateStats::default()
        },
    };
    // One evaluation: nothing left to stop.
    let _ = progress(&p);
    BaselineRun {
        evals: vec![p],
        first_success: done.then_some(0),
        wall_seconds: t0.elapsed().as_secs_f64(),
        diverged: !clone.loss.is_finite(),
        env_steps: 0,
        window_starts: Vec::new(),
    }
}
