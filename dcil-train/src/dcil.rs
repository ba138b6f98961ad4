//! Divide & Conquer Imitation Learning (the paper's Algorithms 1 and 2).
//!
//! One goal-conditioned SAC policy is trained on all skills: each episode resets to a skill's
//! start state (selected by fitness-proportionate sampling on the inverse success ratio, or
//! uniformly), runs at most T_i steps, and on success overshoots into the next skill from
//! where the car is. At every gradient step, real successes of non-final skills get the
//! chaining bonus `1 + min_j Q'_j(s', π_det(s', g_{i+1}), g_{i+1})`; part of each batch is
//! relabelled with HER. Evaluation chains the skills with the deterministic policy through
//! dcil-core's [`SkillChain`], as the exported blob will on the device.

use std::time::Instant;

use dcil_core::{
    ChainEvent, ChainState, GoalEncoding, GoalSpace, SkillChain, SkillTable, TimeoutRule,
};
use rand_core::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::env::GoalEnv;
use crate::her_train::{InputCodec, fill_batch, scale_action};
use crate::norm::RunningNorm;
use crate::replay::{HerConfig, RawBatch, ReplayBuffer, Transition};
use crate::rng::uniform_f32;
use crate::sac::{Batch, Sac, SacConfig};
use crate::skills::DemoSkill;

/// The chaining reward given to a real success of a non-final skill.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bonus {
    /// No bonus: a success is worth the success reward (the "no bonus" ablation).
    Off,
    /// The paper: `1 + V'(s', g_{i+1})`, with V' the min of the target critics at the
    /// deterministic action.
    Paper,
    /// The reference code at HEAD: `r + 1 + tanh(V'(s', g_{i+1}) − V'(s_{i+1}, g_{i+1}))`, with
    /// s_{i+1} the next skill's demonstrated start.
    Bounded,
}

/// How the next training skill is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Selection {
    /// The paper: fitness-proportionate on the inverse success ratio over the last `window`
    /// tries (weight 10 when the ratio is ≤ 0.1), uniform until every skill has been tried.
    InverseSuccess {
        /// Sliding window length.
        window: usize,
    },
    /// Uniform over the skills (the reference code in the maze).
    Uniform,
}

/// A DCIL run's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct DcilConfig {
    /// SAC hyper-parameters.
    pub sac: SacConfig,
    /// HER and reward settings.
    pub her: HerConfig,
    /// Batch size.
    pub batch_size: usize,
    /// Gradient steps per env step.
    pub gradient_steps: usize,
    /// Uniform random env steps before learning.
    pub learning_starts: u64,
    /// Replay capacity.
    pub buffer_size: usize,
    /// Env steps at most.
    pub max_steps: u64,
    /// Evaluate the chain every this many env steps.
    pub eval_every: u64,
    /// Stop at the first evaluation that chains every skill.
    pub stop_at_first_chain: bool,
    /// On success, go straight on to the next skill.
    pub overshoot: bool,
    /// The chaining bonus.
    pub bonus: Bonus,
    /// Skill selection.
    pub selection: Selection,
    /// Clip of the normalised observations.
    pub norm_clip: f32,
    /// What evaluation does when a skill times out.
    pub eval_timeout: TimeoutRule,
    /// How the goal enters the policy input.
    pub goal_encoding: GoalEncoding,
    /// Polyak rate of an exponential moving average of the actor's parameters, updated after
    /// every gradient step; when set, evaluations, checkpoints and the returned policy use the
    /// average instead of the latest parameters (`None`: the latest).
    pub actor_ema: Option<f32>,
    /// Training rollouts of a skill whose windowed success ratio is at most 0.1 (the skills the
    /// inverse-success selection weighs most) draw actions with the policy's std multiplied by
    /// this (1: the policy's own noise; the default 3 is the one value tried).
    pub explore_unsolved: f32,
    /// A skill still unsolved after this many attempts in a row explores with twice
    /// `explore_unsolved` (0: never). The default 200 leaves every run whose skills get solved
    /// sooner bit for bit as it was, and frees the skills that stay stuck.
    pub explore_double_after: u32,
    /// Also explore (as an unsolved skill) a solved skill whose successes do not lead on: the
    /// next skill, entered by overshoot from where this one ends, succeeded in at most 10 % of
    /// the last window of such entries while it is itself solved. This is the chain's own
    /// failure mode — a goal reached with a heading from which the next goal is out of reach.
    pub explore_links: bool,
    /// Seed of every random draw.
    pub seed: u64,
}

impl Default for DcilConfig {
    fn default() -> Self {
        Self {
            sac: SacConfig {
                actor_hidden: [64, 64],
                critic_hidden: vec![64, 64],
                actor_lr: 1e-3,
                critic_lr: 1e-3,
                alpha_lr: 1e-3,
                // The reference's choice (HEAD): a small fixed α and no entropy term in the
                // critic target. Automatic tuning from α = 1 makes the steering saturate
                // (bang-bang circles) long enough to stall the sparse-reward skills.
                entropy: crate::sac::EntropyCoef::Fixed(0.01),
                entropy_in_target: false,
                // Every DCIL reward is ≥ 0 (success 1, the bonus 1 + V' with V' clipped too).
                value_floor: Some(0.0),
                ..SacConfig::default()
            },
            her: HerConfig::default(),
            batch_size: 256,
            gradient_steps: 1,
            learning_starts: 1000,
            buffer_size: 1_000_000,
            max_steps: 100_000,
            eval_every: 100,
            stop_at_first_chain: true,
            overshoot: true,
            bonus: Bonus::Paper,
            selection: Selection::InverseSuccess { window: 20 },
            norm_clip: 10.0,
            eval_timeout: TimeoutRule::Continue,
            // A deviation from the paper (absolute goals): the goal relative to p_G(state) lets one
            // manoeuvre serve every skill. It took demo 1 from 11 to 19 of 20 skills chained at
            // 60k env steps (docs/results.md).
            goal_encoding: GoalEncoding::Relative,
            actor_ema: None,
            explore_unsolved: 3.0,
            explore_double_after: 200,
            explore_links: true,
            seed: 0,
        }
    }
}

/// One chained run of the skills.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainRun<const S: usize> {
    /// Every state read by the controller, in order (the initial state first).
    pub states: Vec<[f32; S]>,
    /// The chain's events.
    pub events: Vec<ChainEvent>,
    /// Skills whose goal was reached.
    pub skills_reached: usize,
    /// Whether the last skill's goal was reached.
    pub chain_success: bool,
    /// Highest zone of any state (0 when the task has no zones).
    pub max_zone: u8,
}

/// Chains the skills of `table` from its initial state: one tick reads the state, steps the
/// chain, and applies `policy(state, goal)` scaled to the action bounds.
pub fn run_chain<E, const S: usize, const G: usize, const A: usize, const N: usize>(
    env: &mut E,
    table: &SkillTable<S, G, N>,
    space: &GoalSpace<S, G>,
    rule: TimeoutRule,
    mut policy: impl FnMut(&[f32; S], &[f32; G]) -> [f32; A],
) -> ChainRun<S>
where
    E: GoalEnv<S, G, A>,
{
    env.reset_to(table.initial_state());
    let mut chain = SkillChain::new(table, space, rule);
    let mut run = ChainRun {
        states: Vec::new(),
        events: vec![chain.start()],
        skills_reached: 0,
        chain_success: false,
        max_zone: 0,
    };
    loop {
        let s = *env.state();
        run.states.push(s);
        run.max_zone = run.max_zone.max(env.zone(&s).unwrap_or(0));
        let step = chain.step(&space.project(&s));
        run.events.extend(step.event);
        let Some((_, skill)) = step.active else { break };
        let a = policy(&s, &skill.goal);
        env.step(&a);
    }
    run.skills_reached = chain.reached_count();
    run.chain_success = chain.state() == ChainState::Done;
    run
}

/// Chains a loaded blob's skills in `env` with its own policy (dcil-core's inference): the
/// "trainer's evaluation of a blob" the runtime and the firmware are compared with.
pub fn run_loaded<
    E,
    const S: usize,
    const G: usize,
    const IN: usize,
    const H1: usize,
    const H2: usize,
    const A: usize,
    const N: usize,
>(
    env: &mut E,
    loaded: &dcil_core::format::LoadedPolicy<'_, S, G, IN, H1, H2, A, N>,
) -> ChainRun<S>
where
    E: GoalEnv<S, G, A>,
{
    let mut scratch = dcil_core::PolicyScratch::ZERO;
    run_chain(
        env,
        &loaded.skills,
        &loaded.goal_space,
        TimeoutRule::Continue,
        |s, g| {
            let mut a = [0.0; A];
            loaded.policy.act_into(s, g, &mut scratch, &mut a);
            a
        },
    )
}

/// One evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EvalPoint {
    /// Env steps of training so far.
    pub env_steps: u64,
    /// Seconds since training started.
    pub wall_seconds: f64,
    /// Skills reached in the chained run.
    pub skills_reached: usize,
    /// Highest zone reached.
    pub max_zone: u8,
    /// Whether every skill was chained.
    pub chain_success: bool,
    /// Fraction of training rollouts (skill attempts) since the last evaluation that succeeded.
    pub train_success_rate: f32,
    /// The last update's statistics.
    pub last_update: crate::sac::UpdateStats,
}

/// The outcome of [`train`].
#[derive(Debug, Clone)]
pub struct DcilRun<const S: usize> {
    /// The trained agent.
    pub sac: Sac,
    /// The observation statistics, frozen at the end.
    pub norm: RunningNorm,
    /// Every evaluation.
    pub evals: Vec<EvalPoint>,
    /// Env steps at the first evaluation that chained every skill.
    pub first_chain: Option<u64>,
    /// Env steps taken.
    pub env_steps: u64,
    /// Wall-clock seconds of training (evaluations included).
    pub wall_seconds: f64,
    /// The chained run of the returned policy.
    pub final_run: ChainRun<S>,
    /// Env steps at the evaluation whose policy is returned: the first full chain, else the
    /// evaluation that chained the most skills (latest on ties), else the end of training.
    pub policy_from_step: u64,
}

/// A skill at or below this windowed success ratio gets the selection's top weight and the
/// extra exploration.
const UNSOLVED_RATIO: f32 = 0.1;

struct SkillStats {
    window: usize,
    results: Vec<std::collections::VecDeque<bool>>,
    /// Attempts in a row that ended with the skill unsolved.
    unsolved_run: Vec<u32>,
    /// Per skill i: the outcomes of skill i + 1 entered by overshoot from skill i's success.
    links: Vec<std::collections::VecDeque<bool>>,
    /// Entries in a row after which skill i's link was broken.
    broken_run: Vec<u32>,
}

fn push_window(r: &mut std::collections::VecDeque<bool>, window: usize, ok: bool) {
    if r.len() == window {
        r.pop_front();
    }
    r.push_back(ok);
}

/// The share of successes in `r` (`None` when empty).
fn share(r: &std::collections::VecDeque<bool>) -> Option<f32> {
    (!r.is_empty()).then(|| r.iter().filter(|x| **x).count() as f32 / r.len() as f32)
}

/// A run of outcomes in a row that met a condition: one longer, or over.
fn extend_run(run: &mut u32, still: bool) {
    *run = if still { run.saturating_add(1) } else { 0 };
}

impl SkillStats {
    fn new(n: usize, window: usize) -> Self {
        Self {
            window,
            results: vec![Default::default(); n],
            unsolved_run: vec![0; n],
            links: vec![Default::default(); n],
            broken_run: vec![0; n],
        }
    }

    fn record(&mut self, skill: usize, ok: bool) {
        push_window(&mut self.results[skill], self.window, ok);
        let still = self.unsolved(skill);
        extend_run(&mut self.unsolved_run[skill], still);
    }

    /// Records the outcome of an attempt at `skill + 1` entered by overshoot from `skill`.
    fn record_link(&mut self, skill: usize, ok: bool) {
        push_window(&mut self.links[skill], self.window, ok);
        let still = self.link_broken(skill);
        extend_run(&mut self.broken_run[skill], still);
    }

    /// Whether `skill`'s successes fail to lead on: a full window of overshoot entries into
    /// the next skill at most [`UNSOLVED_RATIO`] successful while the next skill is solved.
    fn link_broken(&self, skill: usize) -> bool {
        let l = &self.links[skill];
        l.len() == self.window
            && share(l).is_some_and(|r| r <= UNSOLVED_RATIO)
            && skill + 1 < self.results.len()
            && !self.unsolved(skill + 1)
    }

    /// `skill`'s success ratio over its window (`None` before its first attempt).
    fn ratio(&self, skill: usize) -> Option<f32> {
        share(&self.results[skill])
    }

    /// Whether `skill`'s windowed success ratio is at most [`UNSOLVED_RATIO`] (no attempt yet
    /// counts).
    fn unsolved(&self, skill: usize) -> bool {
        self.ratio(skill).is_none_or(|r| r <= UNSOLVED_RATIO)
    }

    /// The std multiplier of a training rollout of `skill` (`DcilConfig::explore_unsolved`,
    /// doubled after `explore_double_after` unsolved attempts in a row).
    fn explore_scale(&self, skill: usize, cfg: &DcilConfig) -> f32 {
        // A factor of 1 is "the policy's own noise", doubled or not.
        if cfg.explore_unsolved == 1.0 {
            return 1.0;
        }
        let run = if self.unsolved(skill) {
            self.unsolved_run[skill]
        } else if cfg.explore_links && self.link_broken(skill) {
            self.broken_run[skill]
        } else {
            return 1.0;
        };
        let stuck = cfg.explore_double_after > 0 && run >= cfg.explore_double_after;
        cfg.explore_unsolved * if stuck { 2.0 } else { 1.0 }
    }

    /// Fitness-proportionate (roulette-wheel) selection on the inverse success ratio.
    fn select(&self, rng: &mut impl Rng) -> usize {
        let n = self.results.len();
        if self.results.iter().any(|r| r.is_empty()) {
            return crate::rng::below(rng, n);
        }
        let w: Vec<f32> = (0..n)
            .map(|i| match self.ratio(i) {
                Some(sr) if sr > UNSOLVED_RATIO => 1.0 / sr,
                _ => 10.0,
            })
            .collect();
        let total: f32 = w.iter().sum();
        let mut pick = uniform_f32(rng) * total;
        for (i, wi) in w.iter().enumerate() {
            if pick < *wi {
                return i;
            }
            pick -= wi;
        }
        n - 1
    }
}

/// Trains a DCIL policy on `env` for the extracted `skills`; `table` is the same skills as
/// dcil-core's table (for evaluation). `progress` is called after every evaluation.
pub fn train<E, const S: usize, const G: usize, const A: usize, const N: usize>(
    env: &mut E,
    skills: &[DemoSkill<S, G>],
    table: &SkillTable<S, G, N>,
    cfg: &DcilConfig,
    mut progress: impl FnMut(&EvalPoint),
) -> DcilRun<S>
where
    E: GoalEnv<S, G, A>,
{
    assert!(
        !skills.is_empty() && skills.len() == table.len(),
        "skills and table differ"
    );
    let t0 = Instant::now();
    let n_skills = skills.len();
    let od = S + G;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(cfg.seed);
    let mut sac = Sac::new(cfg.sac.clone(), od, A, cfg.batch_size, &mut rng);
    let mut norm = RunningNorm::new(od, cfg.norm_clip);
    let mut buffer = ReplayBuffer::<S, G, A>::new(cfg.buffer_size);
    let mut raw = RawBatch::default();
    let mut batch = Batch::new(cfg.batch_size, od, A);
    let mut bonus = BonusWork::new(cfg.batch_size, od);
    let space = *env.goal_space();
    let codec = InputCodec {
        space,
        encoding: cfg.goal_encoding,
    };
    let mut stats = SkillStats::new(
        n_skills,
        match cfg.selection {
            Selection::InverseSuccess { window } => window.max(1),
            Selection::Uniform => 1,
        },
    );
    let select = |stats: &SkillStats, rng: &mut Xoshiro256PlusPlus| match cfg.selection {
        Selection::InverseSuccess { .. } => stats.select(rng),
        Selection::Uniform => crate::rng::below(rng, n_skills),
    };
    let mut x = vec![0.0f32; od];
    let mut obs = vec![0.0f32; od];
    let (mut attempts, mut successes) = (0u32, 0u32);
    let mut evals = Vec::new();
    let mut first_chain = None;
    let mut last_update = crate::sac::UpdateStats::default();
    // The best evaluated policy so far: (skills reached, env steps, actor parameters, norm).
    let mut best: Option<(usize, u64, Vec<f32>, RunningNorm)> = None;
    // The averaged actor: (its rate, its parameters).
    let mut ema = cfg
        .actor_ema
        .map(|tau| (tau, sac.actor().params().to_vec()));

    let mut skill = select(&stats, &mut rng);
    env.reset_to(&skills[skill].start);
    // The stats only change when a rollout ends, so a rollout's noise is set at its start.
    let mut scale = stats.explore_scale(skill, cfg);
    // Whether the current rollout was entered by overshoot (from skill − 1's success).
    let mut overshot = false;
    let mut t = 0u32;
    let mut env_steps = 0;
    for step in 1..=cfg.max_steps {
        env_steps = step;
        let sk = &skills[skill];
        let state = *env.state();
        codec.write(&state, &sk.goal, &mut x);
        norm.update(&x);
        norm.normalize(&x, &mut obs);
        let mut a = [0.0f32; A];
        if step <= cfg.learning_starts {
            a.iter_mut()
                .for_each(|v| *v = 2.0 * uniform_f32(&mut rng) - 1.0);
        } else {
            sac.act_stochastic_scaled(&obs, &mut rng, scale, &mut a);
        }
        env.step(&scale_action(env.action_bounds(), &a));
        t += 1;
        let success = space.reached(&env.achieved(), &sk.goal, sk.eps);
        let timeout = !success && t >= sk.budget;
        buffer.push(Transition {
            state,
            action: a,
            next_state: *env.state(),
            goal: sk.goal,
            eps: sk.eps,
            timeout,
            tag: skill as u16,
        });
        if success || timeout {
            buffer.end_episode();
            stats.record(skill, success);
            if overshot {
                stats.record_link(skill - 1, success);
            }
            attempts += 1;
            successes += u32::from(success);
            t = 0;
            overshot = success && cfg.overshoot && skill + 1 < n_skills;
            if overshot {
                skill += 1;
            } else {
                skill = select(&stats, &mut rng);
                env.reset_to(&skills[skill].start);
            }
            scale = stats.explore_scale(skill, cfg);
        }
        if step > cfg.learning_starts {
            for _ in 0..cfg.gradient_steps {
                buffer.sample(cfg.batch_size, &cfg.her, &space, &mut rng, &mut raw);
                fill_batch(&raw, &codec, &norm, &mut batch);
                bonus.apply(
                    cfg.bonus, &cfg.her, &raw, skills, &codec, &norm, &mut sac, &mut batch,
                );
                last_update = sac.update(&batch, &mut rng);
                if let Some((tau, e)) = ema.as_mut() {
                    for (e, p) in e.iter_mut().zip(sac.actor().params()) {
                        *e += *tau * (p - *e);
                    }
                }
            }
        }
        if cfg.eval_every > 0 && step % cfg.eval_every == 0 {
            // With an averaged actor, the average is what is evaluated and kept.
            if let Some((_, e)) = ema.as_mut() {
                sac.actor_mut().params_mut().swap_with_slice(e);
            }
            let run = evaluate(env, table, &codec, cfg.eval_timeout, &mut sac, &norm);
            let p = EvalPoint {
                env_steps: step,
                wall_seconds: t0.elapsed().as_secs_f64(),
                skills_reached: run.skills_reached,
                max_zone: run.max_zone,
                chain_success: run.chain_success,
                train_success_rate: if attempts == 0 {
                    0.0
                } else {
                    successes as f32 / attempts as f32
                },
                last_update,
            };
            (attempts, successes) = (0, 0);
            if best.as_ref().is_none_or(|b| run.skills_reached >= b.0) {
                best = Some((
                    run.skills_reached,
                    step,
                    sac.actor().params().to_vec(),
                    norm.clone(),
                ));
            }
            if let Some((_, e)) = ema.as_mut() {
                sac.actor_mut().params_mut().swap_with_slice(e);
            }
            progress(&p);
            evals.push(p);
            // Evaluation moved the env: restart a training rollout.
            buffer.end_episode();
            skill = select(&stats, &mut rng);
            env.reset_to(&skills[skill].start);
            scale = stats.explore_scale(skill, cfg);
            overshot = false;
            t = 0;
            if run.chain_success && first_chain.is_none() {
                first_chain = Some(step);
                if cfg.stop_at_first_chain {
                    break;
                }
            }
        }
    }
    let wall_seconds = t0.elapsed().as_secs_f64();
    // The returned policy is the average (at a first chain, the one just evaluated).
    if let Some((_, e)) = &ema {
        sac.actor_mut().params_mut().copy_from_slice(e);
    }
    let mut final_run = evaluate(env, table, &codec, cfg.eval_timeout, &mut sac, &norm);
    let mut policy_from_step = env_steps;
    // Checkpoint selection by evaluation: keep the best chain seen, not the last weights.
    if let Some((reached, at, params, best_norm)) = best
        && !final_run.chain_success
        && reached > final_run.skills_reached
    {
        sac.actor_mut().params_mut().copy_from_slice(&params);
        norm = best_norm;
        final_run = evaluate(env, table, &codec, cfg.eval_timeout, &mut sac, &norm);
        policy_from_step = at;
    }
    DcilRun {
        sac,
        norm,
        evals,
        first_chain,
        env_steps,
        wall_seconds,
        final_run,
        policy_from_step,
    }
}

/// The chained run of the trainer's deterministic policy (bit for bit the exported one).
pub fn evaluate<E, const S: usize, const G: usize, const A: usize, const N: usize>(
    env: &mut E,
    table: &SkillTable<S, G, N>,
    codec: &InputCodec<S, G>,
    rule: TimeoutRule,
    sac: &mut Sac,
    norm: &RunningNorm,
) -> ChainRun<S>
where
    E: GoalEnv<S, G, A>,
{
    let bounds = *env.action_bounds();
    let mut x = vec![0.0f32; S + G];
    let mut obs = vec![0.0f32; S + G];
    run_chain(env, table, &codec.space, rule, |s, g| {
        codec.write(s, g, &mut x);
        norm.normalize(&x, &mut obs);
        let mut a = [0.0f32; A];
        sac.act_deterministic(&obs, &mut a);
        scale_action(&bounds, &a)
    })
}

/// Buffers of the chaining bonus.
struct BonusWork {
    rows: Vec<usize>,
    obs: Vec<f32>,
    demo_obs: Vec<f32>,
    v: Vec<f32>,
    v_demo: Vec<f32>,
    x: Vec<f32>,
}

impl BonusWork {
    fn new(n: usize, od: usize) -> Self {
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
    fn apply<const S: usize, const G: usize, const A: usize>(
        &mut self,
        bonus: Bonus,
        her: &HerConfig,
        raw: &RawBatch<S, G, A>,
        skills: &[DemoSkill<S, G>],
        codec: &InputCodec<S, G>,
        norm: &RunningNorm,
        sac: &mut Sac,
        batch: &mut Batch,
    ) {
        if bonus == Bonus::Off {
            return;
        }
        let od = S + G;
        self.rows.clear();
        for i in 0..raw.len() {
            let k = usize::from(raw.tag[i]);
            if raw.success[i] && !raw.relabelled[i] && k + 1 < skills.len() {
                let m = self.rows.len();
                let next = &skills[k + 1];
                codec.write(&raw.next_state[i], &next.goal, &mut self.x);
                norm.normalize(&self.x, &mut self.obs[m * od..(m + 1) * od]);
                if bonus == Bonus::Bounded {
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
        if bonus == Bonus::Bounded {
            sac.target_value(&self.demo_obs, m, &mut self.v_demo);
        }
        for (j, &i) in self.rows.iter().enumerate() {
            batch.rew[i] = match bonus {
                Bonus::Paper => 1.0 + self.v[j],
                Bonus::Bounded => {
                    her.success_reward + 1.0 + libm::tanhf(self.v[j] - self.v_demo[j])
                }
                Bonus::Off => batch.rew[i],
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::SkillStats;

    #[test]
    fn unsolved_skills_and_their_runs_of_attempts() {
        let mut st = SkillStats::new(2, 10);
        // No attempt yet counts as unsolved; a run of failures grows the count.
        assert!(st.unsolved(0));
        for _ in 0..25 {
            st.record(0, false);
        }
        assert_eq!(st.unsolved_run[0], 25);
        // One success in a window of 10 is still ≤ 10 %: unsolved, the run goes on.
        st.record(0, true);
        assert!(st.unsolved(0));
        assert_eq!(st.unsolved_run[0], 26);
        // Two in the window are 20 %: solved, and the run starts again.
        st.record(0, true);
        assert!(!st.unsolved(0));
        assert_eq!(st.unsolved_run[0], 0);
        // The other skill is untouched.
        assert_eq!(st.unsolved_run[1], 0);
        assert!(st.unsolved(1));
    }

    #[test]
    fn a_link_is_broken_when_the_next_skill_works_but_not_from_this_ones_end() {
        let cfg = super::DcilConfig::default();
        let mut st = SkillStats::new(2, 10);
        // Skill 1 solved from its own start.
        for _ in 0..10 {
            st.record(1, true);
        }
        assert_eq!(st.explore_scale(0, &cfg), cfg.explore_unsolved);
        for _ in 0..10 {
            st.record(0, true);
        }
        assert_eq!(st.explore_scale(0, &cfg), 1.0);
        // Nine failed entries are not yet a full window; the tenth is.
        for k in 0..10 {
            assert!(!st.link_broken(0), "entry {k}");
            st.record_link(0, false);
        }
        assert!(st.link_broken(0));
        assert_eq!(st.explore_scale(0, &cfg), cfg.explore_unsolved);
        let off = super::DcilConfig {
            explore_links: false,
            ..cfg.clone()
        };
        assert_eq!(st.explore_scale(0, &off), 1.0);
        // A factor of 1 stays the policy's own noise, even once stuck.
        let one = super::DcilConfig {
            explore_unsolved: 1.0,
            explore_double_after: 1,
            ..cfg.clone()
        };
        assert_eq!(st.explore_scale(0, &one), 1.0);
        let stuck = super::DcilConfig {
            explore_double_after: 1,
            ..cfg.clone()
        };
        assert_eq!(st.explore_scale(0, &stuck), 2.0 * cfg.explore_unsolved);
        // The link does not count while the next skill is unsolved on its own.
        for _ in 0..10 {
            st.record(1, false);
        }
        assert!(!st.link_broken(0));
        // Two successes in the window mend it.
        for _ in 0..10 {
            st.record(1, true);
        }
        st.record_link(0, true);
        assert!(st.link_broken(0));
        st.record_link(0, true);
        assert!(!st.link_broken(0));
        assert_eq!(st.broken_run[0], 0);
    }
}
