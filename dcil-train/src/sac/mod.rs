//! Soft Actor-Critic (Haarnoja et al. 2018) as Stable-Baselines3 implements it: squashed
//! Gaussian actor with the tanh log-probability correction and clamped log-std, twin critics,
//! Polyak-averaged target critics, fixed or automatically tuned entropy coefficient.
//!
//! One [`Sac::update`] is one gradient step on a [`Batch`] of normalised observations. The
//! DCIL chaining bonus is a reward transform applied to the batch before the update: it calls
//! [`Sac::target_value`] (target critics, deterministic current actor) on the batch's next
//! observations re-conditioned on the next skill's goal.

use rand_core::Rng;

use crate::nn::{Adam, Mlp, MlpWork, polyak};
use crate::rng::fill_normal;

mod batch;
mod critic;
mod pool;

pub use crate::config::sac::{EntropyCoef, SacConfig};
pub use batch::{Batch, UpdateStats};
use critic::CriticSlot;
pub use pool::adopt as adopt_thread;

/// The most action dimensions (the blob format's capacity; Fetch has 9).
pub const MAX_ACTIONS: usize = dcil_core::format::MAX_ACTION;

/// `v` clipped from below at `floor` ([`SacConfig::value_floor`]; `-inf` leaves it, NaN
/// included, as it is).
fn floored(floor: f32, v: f32) -> f32 {
    if floor == f32::NEG_INFINITY {
        v
    } else {
        v.max(floor)
    }
}

#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct Work {
    noise: Vec<f32>,
    actor: MlpWork,
    eps: Vec<f32>,
    a: Vec<f32>,
    std: Vec<f32>,
    ls_free: Vec<f32>,
    logp: Vec<f32>,
    q_in: Vec<f32>,
    y: Vec<f32>,
    q_min_is_1: Vec<bool>,
    q_min_is_0: Vec<bool>,
    g_act: Vec<f32>,
    d_actor: Vec<f32>,
    grads_actor: Vec<f32>,
    single: [Vec<f32>; 2],
    /// The smoothness term's buffers (made at its first use; [`Sac::set_smoothness`]).
    #[serde(default)]
    smooth: Option<Box<SmoothWork>>,
}

/// What the smoothness term ([`Sac::set_smoothness`]) needs besides the actor's own pass: the moved
/// inputs, their forward pass, the two output gradients and the parameter gradients.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct SmoothWork {
    obs: Vec<f32>,
    work: MlpWork,
    d_out: Vec<f32>,
    d_moved: Vec<f32>,
    grads: Vec<f32>,
}

/// SAC's networks, optimisers and work buffers.
/// (Serialisable whole, work buffers included, so a checkpoint resumes bit for bit.)
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Sac {
    cfg: SacConfig,
    obs_dim: usize,
    act_dim: usize,
    batch_cap: usize,
    actor: Mlp,
    actor_opt: Adam,
    critics: [CriticSlot; 2],
    log_alpha: f32,
    alpha_opt: Option<Adam>,
    target_entropy: f32,
    w: Work,
    /// The smoothness term's weight and noise ([`Sac::set_smoothness`]; none: SAC's loss).
    #[serde(default)]
    smooth: Option<(f32, f32)>,
}

const HALF_LN_2PI: f32 = 0.918_938_5;

/// log(1 − tanh²(u)) = 2·(ln 2 − u − softplus(−2u)), stable for every u.
fn log_one_minus_tanh_sq(u: f32) -> f32 {
    let x = -2.0 * u;
    let softplus = x.max(0.0) + libm::log1pf(libm::expf(-x.abs()));
    2.0 * (core::f32::consts::LN_2 - u - softplus)
}

/// Writes `[obs, act]` rows into `q_in`.
fn fill_q_in(q_in: &mut [f32], obs: &[f32], act: &[f32], n: usize, od: usize, ad: usize) {
    for b in 0..n {
        let row = &mut q_in[b * (od + ad)..(b + 1) * (od + ad)];
        row[..od].copy_from_slice(&obs[b * od..(b + 1) * od]);
        row[od..].copy_from_slice(&act[b * ad..(b + 1) * ad]);
    }
}

impl Sac {
    /// Fresh networks for `obs_dim` inputs and `act_dim` actions, an actor with two hidden
    /// layers of `actor_hidden` units, batches up to `cfg.batch_size`.
    pub fn new(
        cfg: SacConfig,
        obs_dim: usize,
        act_dim: usize,
        actor_hidden: [usize; 2],
        rng: &mut impl Rng,
    ) -> Self {
        let batch_cap = cfg.batch_size;
        assert!(
            (1..=MAX_ACTIONS).contains(&act_dim),
            "SAC supports 1 to 16 action dimensions"
        );
        let actor_sizes = [obs_dim, actor_hidden[0], actor_hidden[1], 2 * act_dim];
        let mut critic_sizes = vec![obs_dim + act_dim];
        critic_sizes.extend(&cfg.critic_hidden);
        critic_sizes.push(1);
        let actor = Mlp::new(&actor_sizes, rng);
        let c0 = Mlp::new(&critic_sizes, rng);
        let c1 = Mlp::new(&critic_sizes, rng);
        let (log_alpha, alpha_opt, target_entropy) = match cfg.entropy {
            EntropyCoef::Fixed(a) => (libm::logf(a), None, 0.0),
            EntropyCoef::Auto { init, target } => (
                libm::logf(init),
                Some(Adam::new(1, cfg.alpha_lr)),
                target.unwrap_or(-(act_dim as f32)),
            ),
        };
        let n = batch_cap;
        let w = Work {
            noise: vec![0.0; n * act_dim],
            actor: actor.work(n),
            eps: vec![0.0; n * act_dim],
            a: vec![0.0; n * act_dim],
            std: vec![0.0; n * act_dim],
            ls_free: vec![0.0; n * act_dim],
            logp: vec![0.0; n],
            q_in: vec![0.0; n * (obs_dim + act_dim)],
            y: vec![0.0; n],
            q_min_is_0: vec![false; n],
            q_min_is_1: vec![false; n],
            g_act: vec![0.0; n * act_dim],
            d_actor: vec![0.0; n * 2 * act_dim],
            grads_actor: vec![0.0; actor.params().len()],
            single: [Vec::new(), Vec::new()],
            smooth: None,
        };
        Self {
            actor_opt: Adam::new(actor.params().len(), cfg.actor_lr),
            critics: [
                CriticSlot::new(c0, cfg.critic_lr, n, act_dim),
                CriticSlot::new(c1, cfg.critic_lr, n, act_dim),
            ],
            cfg,
            obs_dim,
            act_dim,
            batch_cap,
            actor,
            log_alpha,
            alpha_opt,
            target_entropy,
            w,
            smooth: None,
        }
    }

    /// Adds to the actor's loss the smoothness term of weight `weight` with noise of std
    /// `sigma` (in the normalised input's units) ([`crate::dcil::DcilConfig::smooth_weight`]):
    /// `λ/n · Σ ‖tanh μ(x) − tanh μ(x̃)‖²`, x̃ = x + σ·z, pulls the actor's actions at nearby
    /// inputs together (CAPS' spatial term, Mysore et al. 2021); a weight of 0
    /// (or less) is none.
    pub fn set_smoothness(&mut self, weight: f32, sigma: f32) {
        self.smooth = (weight > 0.0).then_some((weight, sigma));
    }

    /// Whether every parameter (actor, critics, target critics, log α) is finite: a diverged
    /// update makes some NaN or infinite.
    pub fn is_finite(&self) -> bool {
        let nets = [&self.actor]
            .into_iter()
            .chain(self.critics.iter().flat_map(|c| [&c.net, &c.target]));
        self.log_alpha.is_finite() && nets.flat_map(|m| m.params()).all(|p| p.is_finite())
    }

    /// The configuration.
    pub fn config(&self) -> &SacConfig {
        &self.cfg
    }
    /// The actor network: outputs `[mean (A), log_std (A)]`.
    pub fn actor(&self) -> &Mlp {
        &self.actor
    }
    /// The actor, mutably (tests and gradient checks).
    pub fn actor_mut(&mut self) -> &mut Mlp {
        &mut self.actor
    }
    /// Critic `j`.
    pub fn critic(&self, j: usize) -> &Mlp {
        &self.critics[j].net
    }
    /// Critic `j`, mutably.
    pub fn critic_mut(&mut self, j: usize) -> &mut Mlp {
        &mut self.critics[j].net
    }
    /// Target critic `j`.
    pub fn target(&self, j: usize) -> &Mlp {
        &self.critics[j].target
    }
    /// The current α.
    pub fn alpha(&self) -> f32 {
        libm::expf(self.log_alpha)
    }
    /// Observation width.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }
    /// Action width.
    pub fn act_dim(&self) -> usize {
        self.act_dim
    }

    /// The deterministic action `tanh(mean)` for one normalised observation, computed with
    /// dcil-core's kernels (what the exported policy computes).
    pub fn act_deterministic(&mut self, obs: &[f32], out: &mut [f32]) {
        let mut raw = [0.0f32; 2 * MAX_ACTIONS];
        let a = self.act_dim;
        self.actor
            .forward_one(obs, &mut raw[..2 * a], &mut self.w.single);
        for (o, m) in out.iter_mut().zip(&raw[..a]) {
            *o = dcil_core::nn::activation::tanh(*m);
        }
    }

    /// A stochastic action `tanh(mean + std·ε)` for one normalised observation.
    pub fn act_stochastic(&mut self, obs: &[f32], rng: &mut impl Rng, out: &mut [f32]) {
        self.act_stochastic_scaled(obs, rng, 1.0, out);
    }

    /// [`Self::act_stochastic`] with the policy's std multiplied by `scale` (exploration
    /// beyond the policy's own; the actor's loss is unchanged).
    pub fn act_stochastic_scaled(
        &mut self,
        obs: &[f32],
        rng: &mut impl Rng,
        scale: f32,
        out: &mut [f32],
    ) {
        let mut raw = [0.0f32; 2 * MAX_ACTIONS];
        let mut eps = [0.0f32; MAX_ACTIONS];
        let a = self.act_dim;
        self.actor
            .forward_one(obs, &mut raw[..2 * a], &mut self.w.single);
        fill_normal(rng, &mut eps[..a]);
        let (lo, hi) = self.cfg.log_std_bounds;
        for k in 0..a {
            let ls = raw[a + k].clamp(lo, hi);
            out[k] = libm::tanhf(raw[k] + scale * libm::expf(ls) * eps[k]);
        }
    }

    /// `min_j Q'_j(s, tanh(mean(s)))` for `n` normalised observations: the chaining bonus's
    /// value estimate (target critics, deterministic current actor).
    pub fn target_value(&mut self, obs: &[f32], n: usize, out: &mut [f32]) {
        assert!(n <= self.batch_cap);
        let (od, ad) = (self.obs_dim, self.act_dim);
        self.actor.forward(obs, n, &mut self.w.actor);
        let raw = self.w.actor.output();
        for b in 0..n {
            for k in 0..ad {
                self.w.a[b * ad + k] = libm::tanhf(raw[b * 2 * ad + k]);
            }
        }
        fill_q_in(&mut self.w.q_in, obs, &self.w.a, n, od, ad);
        self.targets_forward(n);
        let [c0, c1] = &self.critics;
        for (b, o) in out.iter_mut().take(n).enumerate() {
            let v = c0.target_work.output()[b].min(c1.target_work.output()[b]);
            *o = floored(self.cfg.value_floor, v);
        }
    }

    fn targets_forward(&mut self, n: usize) {
        let q_in = &self.w.q_in;
        let [c0, c1] = &mut self.critics;
        rayon::join(
            || c0.target.forward(q_in, n, &mut c0.target_work),
            || c1.target.forward(q_in, n, &mut c1.target_work),
        );
    }

    /// Runs the actor on `obs` with noise `eps` and leaves actions, log-probabilities and the
    /// pieces of the reparametrisation in the work area.
    fn sample(actor: &Mlp, w: &mut Work, cfg: &SacConfig, obs: &[f32], n: usize, eps: &[f32]) {
        let ad = actor.output_dim() / 2;
        let (lo, hi) = cfg.log_std_bounds;
        actor.forward(obs, n, &mut w.actor);
        let Work {
            actor: aw,
            eps: w_eps,
            std: w_std,
            a: w_a,
            ls_free,
            logp: w_logp,
            ..
        } = w;
        let raw = aw.output();
        for b in 0..n {
            let mut logp = 0.0;
            for k in 0..ad {
                let i = b * ad + k;
                let mu = raw[b * 2 * ad + k];
                let ls_raw = raw[b * 2 * ad + ad + k];
                let ls = ls_raw.clamp(lo, hi);
                ls_free[i] = if ls_raw > lo && ls_raw < hi { 1.0 } else { 0.0 };
                let std = libm::expf(ls);
                let e = eps[i];
                let u = mu + std * e;
                w_eps[i] = e;
                w_std[i] = std;
                w_a[i] = libm::tanhf(u);
                logp += -0.5 * e * e - ls - HALF_LN_2PI - log_one_minus_tanh_sq(u);
            }
            w_logp[b] = logp;
        }
    }

    /// The critic targets `y = r + γ(1 − d)(min_j Q'_j(s', a') − [α log π(a'|s')])` with
    /// `a' ~ π(·|s')` drawn with noise `eps_next`; written into the work area and returned.
    pub fn critic_targets(&mut self, batch: &Batch, eps_next: &[f32], alpha: f32) -> &[f32] {
        let (n, od, ad) = (batch.n, self.obs_dim, self.act_dim);
        Self::sample(
            &self.actor,
            &mut self.w,
            &self.cfg,
            &batch.next_obs,
            n,
            eps_next,
        );
        fill_q_in(&mut self.w.q_in, &batch.next_obs, &self.w.a, n, od, ad);
        self.targets_forward(n);
        let ent = if self.cfg.entropy_in_target {
            alpha
        } else {
            0.0
        };
        let [c0, c1] = &self.critics;
        for b in 0..n {
            let q = c0.target_work.output()[b].min(c1.target_work.output()[b]);
            let y =
                batch.rew[b] + self.cfg.gamma * (1.0 - batch.done[b]) * (q - ent * self.w.logp[b]);
            self.w.y[b] = floored(self.cfg.value_floor, y);
        }
        &self.w.y[..n]
    }

    /// Critic `j`'s loss `½ mean (Q_j(s, a) − y)²` and its gradient (into `grads`), with the
    /// targets `y` left by [`Self::critic_targets`].
    pub fn critic_loss_grad(&mut self, batch: &Batch, j: usize, grads: &mut [f32]) -> f32 {
        let (n, od, ad) = (batch.n, self.obs_dim, self.act_dim);
        fill_q_in(&mut self.w.q_in, &batch.obs, &batch.act, n, od, ad);
        self.critics[j].loss_grad(&self.w.q_in, &self.w.y, n, grads)
    }

    /// The actor's loss `mean(α log π(ã|s) − min_j Q_j(s, ã))` with `ã` reparametrised by
    /// `eps`, and its gradient w.r.t. the actor's parameters (into `grads`). Returns the loss
    /// and the mean log-probability.
    pub fn actor_loss_grad(
        &mut self,
        obs: &[f32],
        n: usize,
        eps: &[f32],
        alpha: f32,
        grads: &mut [f32],
    ) -> (f32, f32) {
        Self::sample(&self.actor, &mut self.w, &self.cfg, obs, n, eps);
        self.actor_loss_grad_sampled(obs, n, alpha, grads)
    }

    /// [`Self::actor_loss_grad`] after [`Self::sample`] has run on `obs`.
    fn actor_loss_grad_sampled(
        &mut self,
        obs: &[f32],
        n: usize,
        alpha: f32,
        grads: &mut [f32],
    ) -> (f32, f32) {
        let (od, ad) = (self.obs_dim, self.act_dim);
        let w = &mut self.w;
        fill_q_in(&mut w.q_in, obs, &w.a, n, od, ad);
        let [c0, c1] = &mut self.critics;
        let q_in = &w.q_in;
        rayon::join(
            || c0.net.forward(q_in, n, &mut c0.work),
            || c1.net.forward(q_in, n, &mut c1.work),
        );
        let mut loss = 0.0f64;
        let mut mean_logp = 0.0f64;
        for b in 0..n {
            let (q0, q1) = (c0.work.output()[b], c1.work.output()[b]);
            // Ties (and NaN) go to critic 0, as `min` returns its first argument.
            let second = q1 < q0;
            w.q_min_is_1[b] = second;
            w.q_min_is_0[b] = !second;
            loss += f64::from(alpha * w.logp[b] - q0.min(q1));
            mean_logp += f64::from(w.logp[b]);
        }
        let inv_n = 1.0 / n as f32;
        let (m0, m1) = (&w.q_min_is_0, &w.q_min_is_1);
        rayon::join(
            || c0.action_grad(q_in, n, m0, -inv_n, od),
            || c1.action_grad(q_in, n, m1, -inv_n, od),
        );
        for i in 0..n * ad {
            w.g_act[i] = c0.d_act[i] + c1.d_act[i];
        }
        for b in 0..n {
            for k in 0..ad {
                let i = b * ad + k;
                let a = w.a[i];
                // d log π / du = 2·tanh(u) (from −log(1 − tanh²u)); dL/du adds the critic path.
                let g_u = w.g_act[i] * (1.0 - a * a) + alpha * inv_n * 2.0 * a;
                let g_ls = (-alpha * inv_n + g_u * w.std[i] * w.eps[i]) * w.ls_free[i];
                w.d_actor[b * 2 * ad + k] = g_u;
                w.d_actor[b * 2 * ad + ad + k] = g_ls;
            }
        }
        self.actor
            .backward(obs, n, &mut w.actor, &w.d_actor, Some(grads), None);
        ((loss / n as f64) as f32, (mean_logp / n as f64) as f32)
    }

    /// Adds to `grads` the gradient of the smoothness term `λ/n · Σ ‖tanh μ(x) − tanh μ(x̃)‖²`,
    /// x̃ = x + σ·z, after [`Self::actor_loss_grad_sampled`] on `obs` (whose forward pass it
    /// reuses). Draws the n × obs_dim values of z from `rng`.
    fn add_smoothness(
        &mut self,
        obs: &[f32],
        n: usize,
        weight: f32,
        sigma: f32,
        rng: &mut impl Rng,
        grads: &mut [f32],
    ) {
        let (od, ad) = (self.obs_dim, self.act_dim);
        let actor = &self.actor;
        let batch_cap = self.batch_cap;
        let sw = self.w.smooth.get_or_insert_with(|| {
            Box::new(SmoothWork {
                obs: vec![0.0; batch_cap * od],
                work: actor.work(batch_cap),
                d_out: vec![0.0; batch_cap * 2 * ad],
                d_moved: vec![0.0; batch_cap * 2 * ad],
                grads: vec![0.0; actor.params().len()],
            })
        });
        let moved = &mut sw.obs[..n * od];
        fill_normal(rng, moved);
        for (m, x) in moved.iter_mut().zip(&obs[..n * od]) {
            *m = x + sigma * *m;
        }
        actor.forward(&sw.obs, n, &mut sw.work);
        let (here, there) = (self.w.actor.output(), sw.work.output());
        let c = 2.0 * weight / n as f32;
        sw.d_out[..n * 2 * ad].fill(0.0);
        sw.d_moved[..n * 2 * ad].fill(0.0);
        for b in 0..n {
            for k in 0..ad {
                let i = b * 2 * ad + k;
                let (a, m) = (libm::tanhf(here[i]), libm::tanhf(there[i]));
                sw.d_out[i] = c * (a - m) * (1.0 - a * a);
                sw.d_moved[i] = -c * (a - m) * (1.0 - m * m);
            }
        }
        actor.backward(
            obs,
            n,
            &mut self.w.actor,
            &sw.d_out,
            Some(&mut sw.grads),
            None,
        );
        for (g, s) in grads.iter_mut().zip(&sw.grads) {
            *g += s;
        }
        actor.backward(
            &sw.obs,
            n,
            &mut sw.work,
            &sw.d_moved,
            Some(&mut sw.grads),
            None,
        );
        for (g, s) in grads.iter_mut().zip(&sw.grads) {
            *g += s;
        }
    }

    /// One SAC gradient step on `batch`.
    pub fn update(&mut self, batch: &Batch, rng: &mut impl Rng) -> UpdateStats {
        let (n, od, ad) = (batch.n, self.obs_dim, self.act_dim);
        assert!(n > 0 && n <= self.batch_cap, "batch size out of range");
        pool::adopt_once();
        let alpha = self.alpha();
        let mut noise = std::mem::take(&mut self.w.noise);
        fill_normal(rng, &mut noise[..n * ad]);
        self.critic_targets(batch, &noise, alpha);
        fill_normal(rng, &mut noise[..n * ad]);

        // The actor's sampling for its own step reads only the actor (its large products are
        // split between the threads); then the critics' steps, each followed by its target's
        // Polyak step (the actor step reads neither target), run beside each other: two equal
        // tasks, so neither thread waits long enough to be put to sleep. The same numbers as
        // one after the other.
        Self::sample(&self.actor, &mut self.w, &self.cfg, &batch.obs, n, &noise);
        fill_q_in(&mut self.w.q_in, &batch.obs, &batch.act, n, od, ad);
        let (q_in, y) = (
            std::mem::take(&mut self.w.q_in),
            std::mem::take(&mut self.w.y),
        );
        let tau = self.cfg.tau;
        let [c0, c1] = &mut self.critics;
        let step = |c: &mut CriticSlot| {
            let loss = c.update(&q_in, &y, n);
            polyak(&mut c.target, &c.net, tau);
            loss
        };
        let (l0, l1) = rayon::join(|| step(c0), || step(c1));
        (self.w.q_in, self.w.y) = (q_in, y);
        let mean_q = self.critics[0].work.output()[..n].iter().sum::<f32>() / n as f32;

        let mut grads = std::mem::take(&mut self.w.grads_actor);
        let (actor_loss, mean_logp) =
            self.actor_loss_grad_sampled(&batch.obs, n, alpha, &mut grads);
        if let Some((weight, sigma)) = self.smooth {
            self.add_smoothness(&batch.obs, n, weight, sigma, rng, &mut grads);
        }
        self.actor_opt.step(self.actor.params_mut(), &grads);
        self.w.grads_actor = grads;
        self.w.noise = noise;
        if let Some(opt) = &mut self.alpha_opt {
            // d/d log α of −log α·(log π + H̄), averaged over the batch.
            let g = -(mean_logp + self.target_entropy);
            let mut la = [self.log_alpha];
            opt.step(&mut la, &[g]);
            self.log_alpha = la[0];
        }
        UpdateStats {
            critic_loss: l0 + l1,
            actor_loss,
            alpha,
            mean_log_prob: mean_logp,
            mean_q,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_core::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    const OD: usize = 3;
    const AD: usize = 2;
    const N: usize = 5;

    #[test]
    fn every_action_width_the_format_holds_acts() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        for act in [1, 9, MAX_ACTIONS] {
            let mut sac = Sac::new(SacConfig::sb3(), OD, act, [8, 8], &mut rng);
            let obs = [0.1, -0.2, 0.3];
            let (mut det, mut sto) = (vec![0.0; act], vec![0.0; act]);
            sac.act_deterministic(&obs, &mut det);
            sac.act_stochastic(&obs, &mut rng, &mut sto);
            assert!(
                det.iter().chain(&sto).all(|v| v.abs() <= 1.0),
                "{act}: {det:?} {sto:?}"
            );
        }
    }

    fn setup(entropy_in_target: bool) -> (Sac, Batch) {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        let cfg = SacConfig {
            batch_size: N,
            critic_hidden: vec![8, 8],
            entropy_in_target,
            ..SacConfig::sb3()
        };
        let sac = Sac::new(cfg, OD, AD, [8, 8], &mut rng);
        let mut b = Batch::new(N, OD, AD);
        b.n = N;
        for (k, v) in b.obs.iter_mut().enumerate() {
            *v = ((k as f32) * 0.77).sin();
        }
        for (k, v) in b.next_obs.iter_mut().enumerate() {
            *v = ((k as f32) * 0.53).cos();
        }
        for (k, v) in b.act.iter_mut().enumerate() {
            *v = ((k as f32) * 1.3).sin() * 0.9;
        }
        b.rew = vec![0.0, 1.0, 0.0, 1.5, 0.0];
        b.done = vec![0.0, 1.0, 0.0, 1.0, 0.0];
        (sac, b)
    }

    fn noise(seed: u64) -> Vec<f32> {
        let mut v = vec![0.0; N * AD];
        fill_normal(&mut Xoshiro256PlusPlus::seed_from_u64(seed), &mut v);
        v
    }

    fn close(fd: f64, g: f32, what: &str) {
        assert!(
            (fd - g as f64).abs() < 3e-3 * (1.0 + fd.abs()),
            "{what}: fd {fd} vs analytic {g}"
        );
    }

    #[test]
    fn tanh_correction_is_log_of_one_minus_tanh_squared() {
        for u in [-8.0f32, -2.0, -0.3, 0.0, 0.7, 3.0] {
            let t = (u as f64).tanh();
            let want = (1.0 - t * t).ln();
            assert!((log_one_minus_tanh_sq(u) as f64 - want).abs() < 1e-4, "{u}");
        }
        // Where 1 − tanh² underflows, the stable form stays finite.
        assert!(log_one_minus_tanh_sq(60.0).is_finite());
        assert!(
            (log_one_minus_tanh_sq(60.0) - (2.0 * core::f32::consts::LN_2 - 120.0)).abs() < 1e-3
        );
    }

    #[test]
    fn log_prob_matches_the_change_of_variables() {
        // One action dimension: log π(a) = log N(u; μ, σ) − log(1 − tanh² u).
        let (mut sac, b) = setup(true);
        let eps = noise(1);
        Sac::sample(&sac.actor, &mut sac.w, &sac.cfg, &b.obs, N, &eps);
        for row in 0..N {
            let raw = sac.w.actor.output();
            let mut want = 0.0f64;
            for k in 0..AD {
                let mu = raw[row * 2 * AD + k] as f64;
                let ls = raw[row * 2 * AD + AD + k].clamp(-20.0, 2.0) as f64;
                let u = mu + ls.exp() * eps[row * AD + k] as f64;
                let gauss = -0.5 * ((u - mu) / ls.exp()).powi(2)
                    - ls
                    - 0.5 * (2.0 * std::f64::consts::PI).ln();
                want += gauss - (1.0 - u.tanh().powi(2)).ln();
            }
            assert!((sac.w.logp[row] as f64 - want).abs() < 1e-4, "row {row}");
        }
    }

    #[test]
    fn critic_gradient_matches_finite_differences() {
        for ent in [false, true] {
            let (mut sac, b) = setup(ent);
            let eps = noise(2);
            sac.critic_targets(&b, &eps, 0.2);
            let y = sac.w.y.clone();
            let mut g = vec![0.0; sac.critic(0).params().len()];
            for j in 0..2 {
                sac.critic_loss_grad(&b, j, &mut g);
                let h = 1e-3f32;
                for k in (0..g.len()).step_by(3) {
                    let mut p = sac.clone();
                    let mut q = sac.clone();
                    p.critic_mut(j).params_mut()[k] += h;
                    q.critic_mut(j).params_mut()[k] -= h;
                    let mut scratch = vec![0.0; g.len()];
                    p.w.y = y.clone();
                    q.w.y = y.clone();
                    let lp = p.critic_loss_grad(&b, j, &mut scratch) as f64;
                    let lq = q.critic_loss_grad(&b, j, &mut scratch) as f64;
                    close(
                        (lp - lq) / (2.0 * h as f64),
                        g[k],
                        &format!("critic {j} param {k}"),
                    );
                }
            }
        }
    }

    #[test]
    fn critic_targets_follow_the_bellman_equation() {
        let (mut sac, b) = setup(false);
        let eps = noise(3);
        let y = sac.critic_targets(&b, &eps, 0.5).to_vec();
        let q0 = sac.critics[0].target_work.output().to_vec();
        let q1 = sac.critics[1].target_work.output().to_vec();
        for i in 0..N {
            let want = b.rew[i] + 0.99 * (1.0 - b.done[i]) * q0[i].min(q1[i]);
            assert!((y[i] - want).abs() < 1e-6);
        }
        assert_eq!(y[1], 1.0);
        let (mut sac, _) = setup(true);
        let y = sac.critic_targets(&b, &eps, 0.5).to_vec();
        let logp = sac.w.logp.clone();
        let q0 = sac.critics[0].target_work.output().to_vec();
        let q1 = sac.critics[1].target_work.output().to_vec();
        for i in 0..N {
            let want = b.rew[i] + 0.99 * (1.0 - b.done[i]) * (q0[i].min(q1[i]) - 0.5 * logp[i]);
            assert!((y[i] - want).abs() < 1e-5);
        }
    }

    #[test]
    fn the_value_floor_clips_targets_and_values_from_below() {
        let (mut sac, b) = setup(false);
        // Target critics that say −100 everywhere: an extrapolation error below any return.
        for c in &mut sac.critics {
            if let Some(bias) = c.target.params_mut().last_mut() {
                *bias -= 100.0;
            }
        }
        let eps = noise(5);
        let unclipped = sac.critic_targets(&b, &eps, 0.5).to_vec();
        let mut v = vec![0.0; N];
        sac.target_value(&b.next_obs, N, &mut v);
        assert!(unclipped[0] < -90.0 && v.iter().all(|v| *v < -90.0));
        sac.cfg.value_floor = 0.0;
        let y = sac.critic_targets(&b, &eps, 0.5).to_vec();
        for i in 0..N {
            // Terminal rows keep their reward; bootstrapped ones stop at the floor.
            let want = if b.done[i] == 1.0 { b.rew[i] } else { 0.0 };
            assert_eq!(y[i], want, "row {i}");
        }
        sac.target_value(&b.next_obs, N, &mut v);
        assert!(v.iter().all(|v| *v == 0.0), "{v:?}");
    }

    #[test]
    fn actor_gradient_matches_finite_differences() {
        let (mut sac, b) = setup(true);
        let eps = noise(4);
        let mut g = vec![0.0; sac.actor().params().len()];
        sac.actor_loss_grad(&b.obs, N, &eps, 0.3, &mut g);
        let h = 1e-3f32;
        let mut scratch = vec![0.0; g.len()];
        for k in 0..g.len() {
            let mut p = sac.clone();
            let mut q = sac.clone();
            p.actor_mut().params_mut()[k] += h;
            q.actor_mut().params_mut()[k] -= h;
            let lp = p.actor_loss_grad(&b.obs, N, &eps, 0.3, &mut scratch).0 as f64;
            let lq = q.actor_loss_grad(&b.obs, N, &eps, 0.3, &mut scratch).0 as f64;
            close(
                (lp - lq) / (2.0 * h as f64),
                g[k],
                &format!("actor param {k}"),
            );
        }
    }

    /// The smoothness term `λ/n Σ ‖tanh μ(x) − tanh μ(x + σz)‖²` of `sac`'s actor, z from a
    /// generator seeded with `seed` (as [`Sac::add_smoothness`] draws it).
    fn smoothness(sac: &Sac, obs: &[f32], seed: u64) -> f64 {
        let (w, sigma) = sac.smooth.unwrap();
        let mut z = vec![0.0; N * OD];
        fill_normal(&mut Xoshiro256PlusPlus::seed_from_u64(seed), &mut z);
        let moved: Vec<f32> = obs[..N * OD]
            .iter()
            .zip(&z)
            .map(|(x, z)| x + sigma * z)
            .collect();
        let (mut a, mut m) = (sac.actor.work(N), sac.actor.work(N));
        sac.actor.forward(obs, N, &mut a);
        sac.actor.forward(&moved, N, &mut m);
        let mut sum = 0.0f64;
        for b in 0..N {
            for k in 0..AD {
                let i = b * 2 * AD + k;
                let d = libm::tanhf(a.output()[i]) - libm::tanhf(m.output()[i]);
                sum += f64::from(d * d);
            }
        }
        f64::from(w) * sum / N as f64
    }

    #[test]
    fn the_smoothness_gradient_matches_finite_differences() {
        let (mut sac, b) = setup(true);
        sac.set_smoothness(0.7, 0.3);
        let eps = noise(4);
        let mut g = vec![0.0; sac.actor().params().len()];
        // The actor's own pass first (whose forward the term reuses), then the term alone.
        sac.actor_loss_grad(&b.obs, N, &eps, 0.3, &mut g);
        g.fill(0.0);
        sac.add_smoothness(
            &b.obs,
            N,
            0.7,
            0.3,
            &mut Xoshiro256PlusPlus::seed_from_u64(9),
            &mut g,
        );
        assert!(g.iter().any(|v| *v != 0.0));
        let h = 1e-3f32;
        for k in 0..g.len() {
            let (mut p, mut q) = (sac.clone(), sac.clone());
            p.actor_mut().params_mut()[k] += h;
            q.actor_mut().params_mut()[k] -= h;
            let fd = (smoothness(&p, &b.obs, 9) - smoothness(&q, &b.obs, 9)) / (2.0 * h as f64);
            close(fd, g[k], &format!("actor param {k}"));
        }
        // Off, an update draws nothing more and is SAC's.
        let (mut off, mut on) = (setup(true).0, setup(true).0);
        on.set_smoothness(0.5, 0.05);
        let (mut r0, mut r1) = (
            Xoshiro256PlusPlus::seed_from_u64(1),
            Xoshiro256PlusPlus::seed_from_u64(1),
        );
        off.update(&b, &mut r0);
        on.update(&b, &mut r1);
        assert_ne!(off.actor().params(), on.actor().params());
        assert_eq!(off.critic(0).params(), on.critic(0).params());
        assert_ne!(r0, r1);
    }

    #[test]
    fn entropy_coefficient_moves_towards_the_target() {
        let (mut sac, b) = setup(true);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        // A fresh policy has log-std ≈ 0, entropy well above −dim(A): α must fall.
        let a0 = sac.alpha();
        for _ in 0..20 {
            sac.update(&b, &mut rng);
        }
        assert!(sac.alpha() < a0, "{} !< {a0}", sac.alpha());
        let mut fixed = Sac::new(
            SacConfig {
                entropy: EntropyCoef::Fixed(0.05),
                batch_size: N,
                critic_hidden: vec![8],
                ..SacConfig::sb3()
            },
            OD,
            AD,
            [8, 8],
            &mut rng,
        );
        fixed.update(&b, &mut rng);
        assert!((fixed.alpha() - 0.05).abs() < 1e-7);
    }

    #[test]
    fn same_seed_same_weights() {
        let run = || {
            let (mut sac, b) = setup(true);
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(6);
            for _ in 0..10 {
                sac.update(&b, &mut rng);
            }
            sac
        };
        let (a, b) = (run(), run());
        assert_eq!(a.actor().params(), b.actor().params());
        assert_eq!(a.critic(1).params(), b.critic(1).params());
        assert_eq!(a.target(0).params(), b.target(0).params());
    }

    #[test]
    fn target_value_uses_target_critics_and_the_mean_action() {
        let (mut sac, b) = setup(true);
        let mut v = vec![0.0; N];
        sac.target_value(&b.next_obs, N, &mut v);
        let mut scratch = [Vec::new(), Vec::new()];
        for i in 0..N {
            let o = &b.next_obs[i * OD..(i + 1) * OD];
            let mut raw = [0.0; 2 * AD];
            sac.actor().forward_one(o, &mut raw, &mut scratch);
            let mut qin = o.to_vec();
            qin.extend(raw[..AD].iter().map(|m| m.tanh()));
            let (mut q0, mut q1) = ([0.0], [0.0]);
            sac.target(0).forward_one(&qin, &mut q0, &mut scratch);
            sac.target(1).forward_one(&qin, &mut q1, &mut scratch);
            assert!((v[i] - q0[0].min(q1[0])).abs() < 1e-5);
        }
    }
}
