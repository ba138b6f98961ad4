//! Divide & Conquer Imitation Learning (the paper's Algorithms 1 and 2).
//!
//! One goal-conditioned SAC policy is trained on all skills: each episode resets to a skill's
//! start state (selected by fitness-proportionate sampling on the inverse success ratio, or
//! uniformly), runs at most T_i steps, and on success overshoots into the next skill from
//! where the car is; a skill whose successes do not lead on, or that stays unsolved, also starts
//! some rollouts inside its piece of the demonstration ([`DcilConfig::practice_resets`], a
//! deviation from the paper). At every gradient step, real successes of non-final skills get the
//! chaining bonus, built from the next skill's value `V'(s, g_{i+1}) = min_j Q'_j(s,
//! π_det(s, g_{i+1}), g_{i+1})` ([`BonusForm`]: the paper's `1 + V'(s', g_{i+1})`, or by default
//! the deficit form, which also weighs the arrival against the next skill's demonstrated
//! start); part of each batch is relabelled with HER. Evaluation chains the skills with the
//! deterministic policy through dcil-core's [`SkillChain`](dcil_core::SkillChain), as the
//! exported blob will on the device.

use std::sync::mpsc;
use std::time::Instant;

use dcil_core::{Skill, SkillTable};

pub use crate::run::{EvalPoint, Flow, Stop};
use crate::run::{Limits, Pausable};
use rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use crate::chain_eval::{ChainRun, evaluate};
use crate::codec::{InputCodec, fill_batch};
use crate::config::TrainConfig;
use crate::env::GoalEnv;
use crate::norm::RunningNorm;
use crate::replay::{RawBatch, ReplayBuffer, Transition};
use crate::rng::uniform_f32;
use crate::sac::{Batch, Sac, UpdateStats};
use crate::skills::Skills;

mod bonus;
mod checkpoint;
mod layers;
mod stats;

pub use crate::checkpoint::CheckpointError;
pub use crate::config::dcil::{
    BonusForm, DEFAULT_ARRIVAL_POOL, DEFAULT_BONUS_DEFICIT, DEFAULT_ROBUST_EVERY,
    DEFAULT_ROBUST_TARGET, DcilConfig, Int8Calibration, ROBUST_SEED, Selection,
};
pub use layers::RobustPoint;

use bonus::BonusWork;
use layers::{ActorAverage, Best, RobustBest};
use stats::SkillStats;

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
    /// Env steps at the first strict full chain (every goal, none after a timeout): the same as
    /// `first_chain` or later, and only known past `first_chain` with
    /// [`DcilConfig::strict_stop`].
    pub first_strict_chain: Option<u64>,
    /// Env steps taken.
    pub env_steps: u64,
    /// Wall-clock seconds of training (evaluations included, over every resumed part).
    pub wall_seconds: f64,
    /// The chained run of the returned policy.
    pub final_run: ChainRun<S>,
    /// Env steps at the evaluation whose policy is returned: with the robust stop rule the
    /// most robust measured policy's; else the first full chain, else the evaluation that
    /// chained the most skills (latest on ties), else the end of training.
    pub policy_from_step: u64,
    /// Every robust measurement ([`DcilConfig::robust_runs`]).
    pub robust: Vec<RobustPoint>,
    /// The returned policy's robust measurement, when it is the most robust one.
    pub robust_policy: Option<RobustPoint>,
    /// Updates that left a parameter or a loss non-finite, each rolled back to the last
    /// evaluated parameters.
    pub divergences: u32,
    /// Training stopped because updates kept diverging ([`MAX_ROLLBACKS`] in a row between two
    /// evaluations); the returned policy is the best evaluated one.
    pub diverged: bool,
    /// Raw `[state, goal]` inputs an int8 export calibrates its activations on
    /// ([`DcilConfig::int8_calibration`]): up to [`CALIBRATION_STATES`] replay transitions
    /// evenly spread over the buffer, or every tick of the returned policy's chain.
    pub calibration: Vec<f32>,
}

/// Replay transitions an int8 export is calibrated on.
pub const CALIBRATION_STATES: usize = 4096;

/// Rollbacks tolerated between two evaluations before a run is stopped as diverged.
pub const MAX_ROLLBACKS: u32 = 3;

/// A critic loss beyond this is a blow-up (returns here are at most a few tens).
const LOSS_LIMIT: f32 = 1e6;

/// DCIL in an environment on a skill table: a [`Pausable`] run (the trainer holds its
/// settings).
#[derive(Debug)]
pub struct Job<'a, E, const S: usize, const G: usize, const A: usize, const N: usize> {
    /// The trainer.
    pub trainer: Trainer<S, G, A>,
    /// The environment it trains in.
    pub env: &'a mut E,
    /// The skills.
    pub table: &'a SkillTable<S, G, N>,
}

impl<E, const S: usize, const G: usize, const A: usize, const N: usize> Pausable
    for Job<'_, E, S, G, A, N>
where
    E: GoalEnv<S, G, A>,
{
    fn go(&mut self, on_eval: &mut dyn FnMut(&EvalPoint) -> Flow) -> Stop {
        self.trainer.run(self.env, self.table, on_eval)
    }
    fn checkpoint(&mut self) -> Vec<u8> {
        self.trainer.checkpoint()
    }
    fn env_steps(&self) -> u64 {
        self.trainer.env_steps()
    }
    fn evals(&self) -> &[EvalPoint] {
        self.trainer.evals()
    }
}

/// Everything a run carries from one env step to the next: what a checkpoint holds.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct State<const S: usize, const G: usize, const A: usize> {
    sac: Sac,
    norm: RunningNorm,
    buffer: ReplayBuffer<S, G, A>,
    rng: Xoshiro256PlusPlus,
    stats: SkillStats,
    /// Env steps taken.
    step: u64,
    /// The skill of the current rollout, its actions so far, whether it was entered from where
    /// skill − 1 really ended (by overshoot from its success, or reset to such an arrival), and
    /// its exploration scale (set at its start: the statistics only change when a rollout ends).
    skill: usize,
    t: u32,
    overshot: bool,
    scale: f32,
    /// The environment's state before the next step, and its snapshot (the state alone does not
    /// put every environment back; the snapshot does).
    #[serde(with = "serde_big_array::BigArray")]
    env_state: [f32; S],
    env_snapshot: Vec<f64>,
    /// Per skill: snapshots of where training rollouts really entered it, for
    /// [`DcilConfig::arrival_resets`].
    arrivals: Vec<Arrivals>,
    /// Per skill: the demonstration's states inside its piece, flattened, for
    /// [`DcilConfig::practice_resets`].
    practice: Vec<Vec<f32>>,
    /// The current rollout started at one of those states; it was entered by overshoot from
    /// such a rollout.
    practicing: bool,
    after_practice: bool,
    /// Skill attempts and successes since the last evaluation.
    attempts: u32,
    successes: u32,
    evals: Vec<EvalPoint>,
    first_chain: Option<u64>,
    first_strict_chain: Option<u64>,
    last_update: UpdateStats,
    best: Option<Best>,
    /// The averaged actor.
    ema: Option<ActorAverage>,
    /// Wall seconds of the parts of the run before this process.
    wall_before: f64,
    divergences: u32,
    /// Rollbacks since the last evaluation.
    rollbacks: u32,
    finished: bool,
    diverged: bool,
    /// Robust measurements, and the most robust policy measured.
    #[serde(default)]
    robust: Vec<RobustPoint>,
    #[serde(default)]
    robust_best: Option<RobustBest>,
}

/// A DCIL run in progress: [`Trainer::new`] (or [`Trainer::resume`] from a checkpoint),
/// [`Trainer::run`], [`Trainer::finish`]. A run paused, checkpointed and resumed goes on bit for
/// bit as if it had never stopped.
#[derive(Debug)]
pub struct Trainer<const S: usize, const G: usize, const A: usize> {
    st: State<S, G, A>,
    /// The parameters at the last evaluation: what a diverged update is rolled back to.
    good: Sac,
    raw: RawBatch<S, G, A>,
    batch: Batch,
    bonus: BonusWork,
    x: Vec<f32>,
    obs: Vec<f32>,
    t0: Instant,
    /// The run's settings, given once (to [`Trainer::new`] or [`Trainer::resume`]).
    config: TrainConfig,
}

impl<const S: usize, const G: usize, const A: usize> Trainer<S, G, A> {
    /// A fresh run on `skills`: seeded networks, the first training rollout reset to its
    /// skill's start; later rollouts may start at the skills' practice states
    /// ([`DcilConfig::practice_resets`]), which are part of the run's checkpoint.
    pub fn new<E, const N: usize>(
        env: &mut E,
        skills: &Skills<S, G, N>,
        config: &TrainConfig,
    ) -> Self
    where
        E: GoalEnv<S, G, A>,
    {
        let table = &skills.table;
        let (sc, cfg) = (&config.sac, &config.dcil);
        let od = S + G;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(config.seed);
        let mut sac = Sac::new(sc.clone(), od, A, E::POLICY_HIDDEN, &mut rng);
        sac.set_smoothness(cfg.smooth_weight, cfg.smooth_sigma);
        let stats = SkillStats::new(table.len(), stats_window(config));
        let ema = ActorAverage::new(cfg.actor_ema, &sac);
        let mut st = State {
            norm: RunningNorm::new(od, cfg.norm_clip).with_std_floor(cfg.norm_std_floor),
            buffer: ReplayBuffer::new(sc.buffer_size),
            rng,
            stats,
            step: 0,
            skill: 0,
            t: 0,
            overshot: false,
            scale: 1.0,
            env_state: *env.state(),
            env_snapshot: Vec::new(),
            arrivals: vec![Arrivals::default(); table.len()],
            practice: Vec::new(),
            practicing: false,
            after_practice: false,
            attempts: 0,
            successes: 0,
            evals: Vec::new(),
            first_chain: None,
            first_strict_chain: None,
            last_update: UpdateStats::default(),
            best: None,
            ema,
            wall_before: 0.0,
            divergences: 0,
            rollbacks: 0,
            finished: false,
            diverged: false,
            robust: Vec::new(),
            robust_best: None,
            sac,
        };
        st.start_rollout(env, table.skills(), config);
        st.env_state = *env.state();
        st.env_snapshot = env.snapshot();
        // After the first rollout's start, as the runs before `Skills` made it.
        st.practice = skills.practice.iter().map(|v| v.concat()).collect();
        Self::with_state(st, config)
    }

    fn with_state(st: State<S, G, A>, config: &TrainConfig) -> Self {
        let (n, od) = (config.sac.batch_size, S + G);
        Self {
            good: st.sac.clone(),
            st,
            raw: RawBatch::default(),
            batch: Batch::new(n, od, A),
            bonus: BonusWork::new(n, od),
            x: vec![0.0; od],
            obs: vec![0.0; od],
            t0: Instant::now(),
            config: config.clone(),
        }
    }

    /// Env steps taken so far.
    pub fn env_steps(&self) -> u64 {
        self.st.step
    }

    /// The evaluations so far.
    pub fn evals(&self) -> &[EvalPoint] {
        &self.st.evals
    }

    /// Trains until the step budget, the first full chain (with `early_stop`), divergence, or
    /// a [`Flow::Pause`] from `on_eval`, which sees every evaluation. Each env step is
    /// collected, then learnt from (SAC's gradient steps, with the chaining bonus, the rollback
    /// of a diverged update and the actor's average around them), and every `eval_every` steps
    /// evaluated.
    pub fn run<E, const N: usize>(
        &mut self,
        env: &mut E,
        table: &SkillTable<S, G, N>,
        mut on_eval: impl FnMut(&EvalPoint) -> Flow,
    ) -> Stop
    where
        E: GoalEnv<S, G, A>,
    {
        if self.config.dcil.overlap_updates {
            return self.run_overlapped(env, table, on_eval);
        }
        // The run's own settings (a copy, so that the steps below can borrow the trainer).
        let config = &self.config.clone();
        let codec = self.resume_env(env);
        let limits = Limits::of(config);
        while !self.st.finished && self.st.step < limits.max_steps {
            self.st.step += 1;
            let step = self.st.step;
            if !self.collect(env, table.skills(), config, &codec) {
                self.st.finished = true;
                break;
            }
            if config.sac.trains_at(step) {
                self.update(table.skills(), config, &codec);
            }
            // A non-finite parameter shows in the next update's losses; the last update before
            // an evaluation is checked here, so no such parameter becomes the snapshot.
            let evaluating = limits.evaluates_at(step);
            if evaluating && !self.st.sac.is_finite() {
                self.st.roll_back(&self.good);
            }
            if self.st.finished {
                break;
            }
            if evaluating && self.evaluated(env, table, config, &codec, &mut on_eval) {
                return Stop::Paused;
            }
        }
        self.end_run(env)
    }

    /// The environment back where the run left it (its snapshot, else its state), and the run's
    /// input codec.
    fn resume_env<E: GoalEnv<S, G, A>>(&mut self, env: &mut E) -> InputCodec<S, G> {
        if !env.restore(&self.st.env_snapshot) {
            env.reset_to(&self.st.env_state);
        }
        InputCodec {
            space: *env.goal_space(),
            encoding: self.config.dcil.goal_encoding,
        }
    }

    /// The run's state with the environment's, as a pause or the end leaves it.
    fn keep_env<E: GoalEnv<S, G, A>>(&mut self, env: &E) {
        self.st.env_state = *env.state();
        self.st.env_snapshot = env.snapshot();
    }

    /// The run ended: finished, the environment's state kept.
    fn end_run<E: GoalEnv<S, G, A>>(&mut self, env: &E) -> Stop {
        self.st.finished = true;
        self.keep_env(env);
        Stop::Finished
    }

    /// An evaluation shown to `on_eval`; true when it asks the run to pause (the environment's
    /// state then kept for the checkpoint).
    fn evaluated<E, const N: usize>(
        &mut self,
        env: &mut E,
        table: &SkillTable<S, G, N>,
        config: &TrainConfig,
        codec: &InputCodec<S, G>,
        on_eval: &mut impl FnMut(&EvalPoint) -> Flow,
    ) -> bool
    where
        E: GoalEnv<S, G, A>,
    {
        let p = self.evaluate(env, table, config, codec);
        let pause = on_eval(&p) == Flow::Pause && !self.st.finished;
        if pause {
            self.keep_env(env);
        }
        pause
    }

    /// [`Trainer::run`] with `dcil.overlap_updates`: between two evaluations the learner lives
    /// on an update thread, and the collecting thread acts with a copy of its actor, refreshed
    /// after each round. A round's batches are sampled and normalised here before the env step
    /// it overlaps; at an evaluation, a pause or the end the learner comes back, so what is
    /// evaluated, checkpointed and exported is the learner itself.
    fn run_overlapped<E, const N: usize>(
        &mut self,
        env: &mut E,
        table: &SkillTable<S, G, N>,
        mut on_eval: impl FnMut(&EvalPoint) -> Flow,
    ) -> Stop
    where
        E: GoalEnv<S, G, A>,
    {
        let config = &self.config.clone();
        let sc = &config.sac;
        let codec = self.resume_env(env);
        let limits = Limits::of(config);
        let skills = table.skills();
        let od = S + G;
        // The one round: here while the env step's batches are made, then on the update thread.
        let mut round = Some(Box::new(Round::<S, G, A> {
            batches: (0..sc.gradient_steps)
                .map(|_| (RawBatch::default(), Batch::new(sc.batch_size, od, A)))
                .collect(),
            norm: self.st.norm.clone(),
            rng: Xoshiro256PlusPlus::seed_from_u64(0),
            stats: UpdateStats::default(),
            diverged: false,
            actor: Vec::new(),
        }));
        while !self.st.finished && self.st.step < limits.max_steps {
            // The collecting thread acts with a copy of the learner (only its actor is used).
            let acting = self.st.sac.clone();
            let learner = Learner {
                good: self.good.clone(),
                ema: self.st.ema.take(),
                bonus: std::mem::replace(&mut self.bonus, BonusWork::new(0, od)),
                sac: std::mem::replace(&mut self.st.sac, acting),
            };
            let (to_learner, inbox) = mpsc::channel::<Box<Round<S, G, A>>>();
            let (to_collector, replies) = mpsc::channel::<Box<Round<S, G, A>>>();
            let mut evaluate_now = false;
            let back = std::thread::scope(|scope| {
                let codec = &codec;
                let worker =
                    scope.spawn(move || learn(learner, inbox, to_collector, skills, config, codec));
                while !self.st.finished && self.st.step < limits.max_steps {
                    self.st.step += 1;
                    let step = self.st.step;
                    let trains = sc.trains_at(step) && !self.st.buffer.is_empty();
                    if trains && let Some(mut round) = round.take() {
                        round.rng = round_rng(config.seed, step);
                        for (raw, batch) in &mut round.batches {
                            self.st.buffer.sample(
                                sc.batch_size,
                                &config.her,
                                &codec.space,
                                &mut round.rng,
                                raw,
                            );
                            fill_batch(raw, codec, &self.st.norm, batch);
                        }
                        round.norm.clone_from(&self.st.norm);
                        // The update thread ends only when this sender is dropped.
                        let _ = to_learner.send(round);
                    }
                    let more = self.collect(env, skills, config, codec);
                    if trains {
                        // No reply: the update thread panicked; its join below says why.
                        let Ok(r) = replies.recv() else { break };
                        self.st
                            .sac
                            .actor_mut()
                            .params_mut()
                            .copy_from_slice(&r.actor);
                        self.st.last_update = r.stats;
                        if r.diverged {
                            self.st.count_rollback();
                        }
                        round = Some(r);
                    }
                    if !more {
                        self.st.finished = true;
                    }
                    if self.st.finished {
                        break;
                    }
                    if limits.evaluates_at(step) {
                        evaluate_now = true;
                        break;
                    }
                }
                drop(to_learner);
                worker.join()
            });
            let learner = match back {
                Ok(l) => l,
                Err(panic) => std::panic::resume_unwind(panic),
            };
            self.st.sac = learner.sac;
            self.st.ema = learner.ema;
            self.bonus = learner.bonus;
            if evaluate_now {
                if !self.st.sac.is_finite() {
                    self.st.roll_back(&self.good);
                }
                if self.st.finished {
                    break;
                }
                if self.evaluated(env, table, config, &codec, &mut on_eval) {
                    return Stop::Paused;
                }
            }
        }
        self.end_run(env)
    }

    /// One env step of the running skill's rollout, into the replay buffer; a rollout that ends
    /// (its goal reached, its budget spent) is counted and the next one begun (the next skill,
    /// with overshoot). False when there is no skill to run.
    fn collect<E>(
        &mut self,
        env: &mut E,
        skills: &[Skill<S, G>],
        config: &TrainConfig,
        codec: &InputCodec<S, G>,
    ) -> bool
    where
        E: GoalEnv<S, G, A>,
    {
        let (sc, cfg) = (&config.sac, &config.dcil);
        let st = &mut self.st;
        let Some(sk) = skills.get(st.skill) else {
            return false;
        };
        let space = codec.space;
        let state = *env.state();
        let seen = sensed(&state, &space, cfg, &mut st.rng);
        codec.write(&seen, &sk.goal, &mut self.x);
        st.norm.update(&self.x);
        st.norm.normalize(&self.x, &mut self.obs);
        let mut a = [0.0f32; A];
        if st.step <= sc.learning_starts {
            a.iter_mut()
                .for_each(|v| *v = 2.0 * uniform_f32(&mut st.rng) - 1.0);
        } else {
            st.sac
                .act_stochastic_scaled(&self.obs, &mut st.rng, st.scale, &mut a);
        }
        let mut u = env.action_bounds().scale(&a);
        if cfg.train_action_noise > 0.0 {
            let b = env.action_bounds();
            for ((u, lo), hi) in u.iter_mut().zip(b.low()).zip(b.high()) {
                let e = 2.0 * uniform_f32(&mut st.rng) - 1.0;
                *u = (*u + cfg.train_action_noise * e).clamp(*lo, *hi);
            }
        }
        env.step(&u);
        st.t += 1;
        // Training may aim inside the goal's radius, for a margin the deployed chain keeps.
        let eps = sk.eps * cfg.train_eps_scale;
        let success = space.reached(&env.achieved(), &sk.goal, eps);
        let timeout = !success && st.t >= sk.budget;
        st.buffer.push(Transition {
            state,
            action: a,
            next_state: *env.state(),
            goal: sk.goal,
            eps,
            timeout,
            tag: st.skill as u16,
        });
        if success || timeout {
            st.buffer.end_episode();
            if !st.practicing {
                st.stats.record(st.skill, success);
            }
            if st.overshot && !st.after_practice {
                st.stats.record_link(st.skill - 1, success);
            }
            st.attempts += 1;
            st.successes += u32::from(success);
            st.t = 0;
            if success && config.ablation.overshoot && st.skill + 1 < skills.len() {
                st.overshot = true;
                st.after_practice = st.practicing;
                st.practicing = false;
                st.skill += 1;
                if cfg.arrival_resets > 0.0 {
                    st.arrivals[st.skill].push(env.snapshot(), cfg.arrival_pool);
                }
                st.scale = st.stats.explore_scale(st.skill, cfg);
            } else {
                st.start_rollout(env, skills, config);
            }
        }
        true
    }

    /// SAC's gradient steps on relabelled batches, each with the chaining bonus; an update that
    /// leaves a loss or a parameter non-finite is rolled back to the last evaluated parameters
    /// and ends the step's updates; each healthy one moves the actor's average, if any.
    fn update(&mut self, skills: &[Skill<S, G>], config: &TrainConfig, codec: &InputCodec<S, G>) {
        let sc = &config.sac;
        let st = &mut self.st;
        for _ in 0..sc.gradient_steps {
            st.buffer.sample(
                sc.batch_size,
                &config.her,
                &codec.space,
                &mut st.rng,
                &mut self.raw,
            );
            fill_batch(&self.raw, codec, &st.norm, &mut self.batch);
            st.last_update = gradient_step(
                &mut st.sac,
                &mut st.ema,
                &mut self.bonus,
                (&self.raw, &mut self.batch),
                &st.norm,
                (skills, config, codec),
                &mut st.rng,
            );
            if !healthy(&st.last_update) {
                st.roll_back(&self.good);
                return;
            }
        }
    }

    /// The chained evaluation of the current policy (the actor's average, when there is one):
    /// its point, the best policy kept, the rollback snapshot taken, the first (strict) chain
    /// noted (which ends the run with `early_stop`), and a new training rollout begun.
    fn evaluate<E, const N: usize>(
        &mut self,
        env: &mut E,
        table: &SkillTable<S, G, N>,
        config: &TrainConfig,
        codec: &InputCodec<S, G>,
    ) -> EvalPoint
    where
        E: GoalEnv<S, G, A>,
    {
        let cfg = &config.dcil;
        let early_stop = Limits::of(config).early_stop;
        let st = &mut self.st;
        let step = st.step;
        // With an averaged actor, the average is what is evaluated and kept.
        if let Some(e) = st.ema.as_mut() {
            e.swap(&mut st.sac);
        }
        let run = evaluate(env, table, codec, cfg.eval_timeout, &mut st.sac, &st.norm);
        let robust_due = cfg.robust_runs > 0
            && run.strict()
            && st
                .robust
                .last()
                .is_none_or(|r| step >= r.env_steps.saturating_add(cfg.robust_every));
        let mut robust_met = false;
        if robust_due {
            let calibration = calibration_of(
                cfg.int8_calibration,
                &st.buffer,
                env,
                table,
                codec,
                &mut st.sac,
                &st.norm,
            );
            let point = measure_robust(
                env,
                table,
                codec,
                cfg,
                &mut st.sac,
                &st.norm,
                &calibration,
                step,
            );
            robust_met = point.meets(cfg.robust_target);
            st.robust.push(point);
            RobustBest::consider(&mut st.robust_best, point, &st.sac, &st.norm, calibration);
        }
        let p = EvalPoint {
            env_steps: step,
            wall_seconds: st.wall_before + self.t0.elapsed().as_secs_f64(),
            skills_reached: run.skills_reached,
            max_zone: run.max_zone,
            chain_success: run.task_done,
            chain_strict: run.strict(),
            train_success_rate: if st.attempts == 0 {
                0.0
            } else {
                st.successes as f32 / st.attempts as f32
            },
            last_update: st.last_update,
        };
        (st.attempts, st.successes) = (0, 0);
        Best::consider(&mut st.best, run.skills_reached, step, &st.sac, &st.norm);
        if let Some(e) = st.ema.as_mut() {
            e.swap(&mut st.sac);
        }
        self.good.clone_from(&st.sac);
        st.rollbacks = 0;
        st.evals.push(p);
        // Evaluation moved the env: restart a training rollout.
        st.buffer.end_episode();
        st.start_rollout(env, table.skills(), config);
        st.t = 0;
        // With the robust stop rule, a chain ends the run only once it is robust.
        let robust = cfg.robust_runs > 0;
        if run.task_done && st.first_chain.is_none() {
            st.first_chain = Some(step);
            st.finished |= early_stop && !cfg.strict_stop && !robust;
        }
        if run.strict() && st.first_strict_chain.is_none() {
            st.first_strict_chain = Some(step);
            st.finished |= early_stop && !robust;
        }
        st.finished |= early_stop && robust_met;
        p
    }

    /// The trained policy and what the run measured. The returned policy is the averaged
    /// actor when there is one; if the run did not chain, the best evaluated policy when it
    /// chained more skills.
    pub fn finish<E, const N: usize>(self, env: &mut E, table: &SkillTable<S, G, N>) -> DcilRun<S>
    where
        E: GoalEnv<S, G, A>,
    {
        let wall_seconds = self.st.wall_before + self.t0.elapsed().as_secs_f64();
        let Self { st, config, .. } = self;
        let cfg = &config.dcil;
        let State {
            mut sac,
            mut norm,
            ema,
            best,
            evals,
            first_chain,
            first_strict_chain,
            step,
            divergences,
            diverged,
            buffer,
            robust,
            robust_best,
            ..
        } = st;
        let codec = InputCodec {
            space: *env.goal_space(),
            encoding: cfg.goal_encoding,
        };
        if let Some(e) = &ema {
            e.install(&mut sac);
        }
        // Selection by evaluation: the most robust policy measured (with what its int8 form was
        // calibrated on), else the best chain seen, not the last weights.
        let (final_run, policy_from_step, robust_policy, calibration) = if let Some(b) = robust_best
        {
            sac.actor_mut().params_mut().copy_from_slice(&b.actor);
            norm = b.norm;
            let run = evaluate(env, table, &codec, cfg.eval_timeout, &mut sac, &norm);
            (run, b.point.env_steps, Some(b.point), b.calibration)
        } else {
            let mut run = evaluate(env, table, &codec, cfg.eval_timeout, &mut sac, &norm);
            let mut from = step;
            if let Some(b) = best
                && !run.task_done
                && b.skills_reached > run.skills_reached
            {
                sac.actor_mut().params_mut().copy_from_slice(&b.actor);
                norm = b.norm;
                run = evaluate(env, table, &codec, cfg.eval_timeout, &mut sac, &norm);
                from = b.env_steps;
            }
            let calibration = calibration_of(
                cfg.int8_calibration,
                &buffer,
                env,
                table,
                &codec,
                &mut sac,
                &norm,
            );
            (run, from, None, calibration)
        };
        DcilRun {
            sac,
            norm,
            evals,
            first_chain,
            first_strict_chain,
            env_steps: step,
            wall_seconds,
            final_run,
            policy_from_step,
            divergences,
            diverged,
            calibration,
            robust,
            robust_policy,
        }
    }
}

/// Raw `[state, goal]` rows of up to [`CALIBRATION_STATES`] replay transitions, evenly spread
/// over `buffer`: what an int8 form is calibrated on.
fn calibration_rows<const S: usize, const G: usize, const A: usize>(
    buffer: &ReplayBuffer<S, G, A>,
) -> Vec<f32> {
    buffer
        .spread(CALIBRATION_STATES)
        .flat_map(|t| t.state.iter().chain(&t.goal).copied())
        .collect()
}

/// Raw `[state, goal]` rows an int8 form of the deterministic policy is calibrated on
/// ([`Int8Calibration`]).
fn calibration_of<E, const S: usize, const G: usize, const A: usize, const N: usize>(
    what: Int8Calibration,
    buffer: &ReplayBuffer<S, G, A>,
    env: &mut E,
    table: &SkillTable<S, G, N>,
    codec: &InputCodec<S, G>,
    sac: &mut Sac,
    norm: &RunningNorm,
) -> Vec<f32>
where
    E: GoalEnv<S, G, A>,
{
    match what {
        Int8Calibration::Replay => calibration_rows(buffer),
        Int8Calibration::Chain => crate::chain_eval::chain_rows(env, table, codec, sac, norm),
    }
}

/// What the policy acts on in a training rollout: the state, or with
/// [`DcilConfig::train_goal_noise`] / [`DcilConfig::train_state_noise`] a noisy reading of it
/// (no draw when both are 0).
fn sensed<const S: usize, const G: usize>(
    state: &[f32; S],
    space: &dcil_core::GoalSpace<S, G>,
    cfg: &DcilConfig,
    rng: &mut Xoshiro256PlusPlus,
) -> [f32; S] {
    let (gs, rs) = (cfg.train_goal_noise, cfg.train_state_noise);
    if gs == 0.0 && rs == 0.0 {
        return *state;
    }
    let in_goal = crate::noise::goal_coordinates(space);
    let mut z = [0.0f32; S];
    crate::rng::fill_normal(rng, &mut z);
    let mut seen = *state;
    for ((v, z), g) in seen.iter_mut().zip(z).zip(in_goal) {
        *v += if g { gs } else { rs } * z;
    }
    seen
}

/// The robust measurement at env step `step`: `cfg.robust_runs` chains of the deterministic
/// policy under [`Noise::ROBUSTNESS`](crate::noise::Noise::ROBUSTNESS)'s noise from
/// [`ROBUST_SEED`], and as many of its int8 form calibrated on `calibration`.
#[allow(
    clippy::too_many_arguments,
    reason = "the trainer's parts, borrowed apart"
)]
fn measure_robust<E, const S: usize, const G: usize, const A: usize, const N: usize>(
    env: &mut E,
    table: &SkillTable<S, G, N>,
    codec: &InputCodec<S, G>,
    cfg: &DcilConfig,
    sac: &mut Sac,
    norm: &RunningNorm,
    calibration: &[f32],
    step: u64,
) -> RobustPoint
where
    E: GoalEnv<S, G, A>,
{
    let noise = crate::noise::Noise {
        runs: u64::from(cfg.robust_runs),
        seed: ROBUST_SEED,
        ..crate::noise::Noise::ROBUSTNESS
    };
    let bounds = *env.action_bounds();
    let (mut x, mut obs) = (vec![0.0f32; S + G], vec![0.0f32; S + G]);
    let mut input = |s: &[f32; S], g: &[f32; G], obs: &mut Vec<f32>| {
        codec.write(s, g, &mut x);
        norm.normalize(&x, obs);
    };
    let f32_strict = crate::noise::strict_chains(env, table, &codec.space, &noise, |s, g| {
        input(s, g, &mut obs);
        let mut a = [0.0f32; A];
        sac.act_deterministic(&obs, &mut a);
        bounds.scale(&a)
    });
    let int8_strict = if cfg.robust_int8 {
        crate::export::quantize::<S, G, A>(sac, norm, codec, calibration)
            .ok()
            .map(|q| {
                crate::noise::strict_chains(env, table, &codec.space, &noise, |s, g| {
                    input(s, g, &mut obs);
                    let mut pre = [0.0f32; A];
                    q.forward(&obs, &mut pre);
                    let mut a = [0.0f32; A];
                    bounds.squash(&pre, &mut a);
                    a
                })
            })
    } else {
        None
    };
    let count = |n: u64| u32::try_from(n).unwrap_or(u32::MAX);
    RobustPoint {
        env_steps: step,
        runs: cfg.robust_runs,
        f32_strict: count(f32_strict),
        int8_strict: int8_strict.map(count),
    }
}

/// The update's losses are finite and the critic's has not blown up (a non-finite parameter
/// makes the next update's losses non-finite).
/// What the update thread of `dcil.overlap_updates` holds between two evaluations: the
/// learner, the rollback snapshot, the actor's average and the bonus's buffers.
struct Learner {
    sac: Sac,
    good: Sac,
    ema: Option<ActorAverage>,
    bonus: BonusWork,
}

/// One round of updates, sent to the update thread and back: its batches, the normaliser they
/// were normalised with (the bonus normalises next-goal inputs with it), the round's random
/// stream; back, the last update's figures, whether an update diverged (the learner was then
/// rolled back and the round ended, as in turn) and the actor's parameters after the round.
struct Round<const S: usize, const G: usize, const A: usize> {
    batches: Vec<(RawBatch<S, G, A>, Batch)>,
    norm: RunningNorm,
    rng: Xoshiro256PlusPlus,
    stats: UpdateStats,
    diverged: bool,
    actor: Vec<f32>,
}

/// The random stream of the round of updates at env step `step` of a run seeded `seed`: a
/// function of the two alone, so that a resumed run draws what the unstopped one drew.
fn round_rng(seed: u64, step: u64) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(
        seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ step ^ 0x6F76_6572_6C61_7070,
    )
}

/// The update thread: each round's gradient steps (the chaining bonus, SAC's update, the
/// rollback of a diverged one, the actor's average), until the collecting thread hangs up;
/// then the learner goes back. One rayon thread: the other core collects.
fn learn<const S: usize, const G: usize, const A: usize>(
    mut l: Learner,
    inbox: mpsc::Receiver<Box<Round<S, G, A>>>,
    out: mpsc::Sender<Box<Round<S, G, A>>>,
    skills: &[Skill<S, G>],
    config: &TrainConfig,
    codec: &InputCodec<S, G>,
) -> Learner {
    // A pool that cannot start leaves the joins to rayon's global pool: the same numbers.
    let _ = crate::sac::adopt_thread(1);
    while let Ok(mut r) = inbox.recv() {
        r.diverged = false;
        let Round {
            batches,
            norm,
            rng,
            stats,
            diverged,
            actor,
        } = &mut *r;
        for (raw, batch) in batches.iter_mut() {
            *stats = gradient_step(
                &mut l.sac,
                &mut l.ema,
                &mut l.bonus,
                (raw, batch),
                norm,
                (skills, config, codec),
                rng,
            );
            if !healthy(stats) {
                roll_back_to(&mut l.sac, &mut l.ema, &l.good);
                *diverged = true;
                break;
            }
        }
        actor.clear();
        actor.extend_from_slice(l.sac.actor().params());
        if out.send(r).is_err() {
            break;
        }
    }
    l
}

/// One gradient step on a sampled, normalised batch: the chaining bonus (if on), SAC's update,
/// and the actor's average moved when the update is healthy. Its figures: an unhealthy one is
/// the caller's to roll back. `task`: the skills, the settings and the input codec.
fn gradient_step<const S: usize, const G: usize, const A: usize>(
    sac: &mut Sac,
    ema: &mut Option<ActorAverage>,
    bonus: &mut BonusWork,
    (raw, batch): (&RawBatch<S, G, A>, &mut Batch),
    norm: &RunningNorm,
    task: (&[Skill<S, G>], &TrainConfig, &InputCodec<S, G>),
    rng: &mut Xoshiro256PlusPlus,
) -> UpdateStats {
    let (skills, config, codec) = task;
    let cfg = &config.dcil;
    if let Some(form) = config.ablation.chaining_bonus.then_some(cfg.bonus) {
        bonus.apply(
            form,
            cfg.bonus_deficit,
            &config.her,
            raw,
            skills,
            codec,
            norm,
            sac,
            batch,
        );
    }
    let stats = sac.update(batch, rng);
    if healthy(&stats)
        && let Some(e) = ema.as_mut()
    {
        e.track(sac);
    }
    stats
}

/// The learner back to the rollback snapshot `good`, the actor's average restarted there.
fn roll_back_to(sac: &mut Sac, ema: &mut Option<ActorAverage>, good: &Sac) {
    sac.clone_from(good);
    if let Some(e) = ema.as_mut() {
        e.restart(good);
    }
}

fn healthy(u: &UpdateStats) -> bool {
    u.critic_loss.is_finite() && u.critic_loss.abs() < LOSS_LIMIT && u.actor_loss.is_finite()
}

/// Snapshots of real entries into one skill: a ring of the latest.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
struct Arrivals {
    snapshots: Vec<Vec<f64>>,
    /// The slot the next snapshot overwrites once the ring is full.
    next: usize,
}

impl Arrivals {
    fn push(&mut self, snapshot: Vec<f64>, cap: usize) {
        if self.snapshots.len() < cap.max(1) {
            self.snapshots.push(snapshot);
        } else if let Some(slot) = self.snapshots.get_mut(self.next) {
            *slot = snapshot;
            self.next = (self.next + 1) % self.snapshots.len();
        }
    }
}

impl<const S: usize, const G: usize, const A: usize> State<S, G, A> {
    /// A new training rollout: the next skill selected, the environment reset to its start (or,
    /// with [`DcilConfig::arrival_resets`], to where the chain really entered it).
    fn start_rollout<E: GoalEnv<S, G, A>>(
        &mut self,
        env: &mut E,
        skills: &[dcil_core::Skill<S, G>],
        config: &TrainConfig,
    ) {
        let cfg = &config.dcil;
        self.skill = select(&self.stats, &mut self.rng, config, skills.len());
        self.overshot = false;
        if cfg.arrival_resets > 0.0
            && let Some(pool) = self.arrivals.get(self.skill)
            && !pool.snapshots.is_empty()
            && uniform_f32(&mut self.rng) < cfg.arrival_resets
        {
            let i = crate::rng::below(&mut self.rng, pool.snapshots.len());
            self.overshot = env.restore(&pool.snapshots[i]);
        }
        self.scale = self.stats.explore_scale(self.skill, cfg);
        (self.practicing, self.after_practice) = (false, false);
        if !self.overshot
            && cfg.practice_resets > 0.0
            && (self.stats.link_broken(self.skill)
                || cfg.practice_unsolved && self.stats.stuck(self.skill, cfg.explore_double_after))
            && let Some(inner) = self.practice.get(self.skill)
            && inner.len() >= S
            && uniform_f32(&mut self.rng) < cfg.practice_resets
        {
            let i = crate::rng::below(&mut self.rng, inner.len() / S);
            let mut state = [0.0f32; S];
            state.copy_from_slice(&inner[i * S..(i + 1) * S]);
            env.reset_to(&state);
            (self.practicing, self.scale) = (true, 1.0);
        } else if !self.overshot
            && cfg.inside_resets > 0.0
            && let Some(inner) = self.practice.get(self.skill)
            && inner.len() >= S
            && uniform_f32(&mut self.rng) < cfg.inside_resets
        {
            let i = crate::rng::below(&mut self.rng, inner.len() / S);
            let mut state = [0.0f32; S];
            state.copy_from_slice(&inner[i * S..(i + 1) * S]);
            reset_perturbed(env, &state, cfg, &mut self.rng);
            (self.practicing, self.scale) = (true, 1.0);
        } else if !self.overshot
            && let Some(sk) = skills.get(self.skill)
        {
            reset_perturbed(env, &sk.start, cfg, &mut self.rng);
        }
    }

    /// Back to the last evaluated parameters `good`, counted; the random stream goes on, so the
    /// next batches differ. Past [`MAX_ROLLBACKS`] in a row the run is over, as diverged.
    fn roll_back(&mut self, good: &Sac) {
        roll_back_to(&mut self.sac, &mut self.ema, good);
        self.count_rollback();
    }

    /// Counts a rollback; too many end the run as diverged.
    fn count_rollback(&mut self) {
        self.divergences += 1;
        self.rollbacks += 1;
        if self.rollbacks > MAX_ROLLBACKS {
            self.finished = true;
            self.diverged = true;
        }
    }
}

/// A demonstrated start, or with [`DcilConfig::start_noise`] / [`DcilConfig::start_noise_rest`]
/// a draw around it the environment allows (up to 8 tries, else the start; no draw when both
/// are 0).
fn perturbed_start<E, const S: usize, const G: usize, const A: usize>(
    env: &E,
    start: &[f32; S],
    cfg: &DcilConfig,
    rng: &mut Xoshiro256PlusPlus,
) -> [f32; S]
where
    E: GoalEnv<S, G, A>,
{
    let (gs, rs) = (cfg.start_noise, cfg.start_noise_rest);
    if gs == 0.0 && rs == 0.0 {
        return *start;
    }
    let in_goal = crate::noise::goal_coordinates(env.goal_space());
    for _ in 0..8 {
        let mut z = [0.0f32; S];
        crate::rng::fill_normal(rng, &mut z);
        let mut to = *start;
        for ((v, z), g) in to.iter_mut().zip(z).zip(in_goal) {
            *v += if g { gs } else { rs } * z;
        }
        if env.start_allowed(start, &to) {
            return to;
        }
    }
    *start
}

/// `env` reset to [`perturbed_start`] of `start`, then moved by its own start perturbation at
/// [`DcilConfig::start_perturb`] (none at 0).
fn reset_perturbed<E, const S: usize, const G: usize, const A: usize>(
    env: &mut E,
    start: &[f32; S],
    cfg: &DcilConfig,
    rng: &mut Xoshiro256PlusPlus,
) where
    E: GoalEnv<S, G, A>,
{
    let to = perturbed_start(env, start, cfg, rng);
    env.reset_to(&to);
    if cfg.start_perturb > 0.0 {
        env.perturb_start(cfg.start_perturb, rng);
    }
}

/// The window of the per-skill success ratios (1 with uniform selection).
fn stats_window(config: &TrainConfig) -> usize {
    match config.dcil.selection {
        Selection::Inverse | Selection::InverseLinks => config.dcil.selection_window.max(1),
        Selection::Uniform => 1,
    }
}

/// The next training skill.
fn select(
    stats: &SkillStats,
    rng: &mut Xoshiro256PlusPlus,
    config: &TrainConfig,
    n_skills: usize,
) -> usize {
    match config.dcil.selection {
        Selection::Inverse => stats.select(rng, false),
        Selection::InverseLinks => stats.select(rng, true),
        Selection::Uniform => crate::rng::below(rng, n_skills),
    }
}

/// Trains a DCIL policy on `env` for `skills` (resetting to their starts, and to their
/// practice states as the settings say), in one go, as `dcil train` does. `progress` is called
/// after every evaluation.
pub fn train<E, const S: usize, const G: usize, const A: usize, const N: usize>(
    env: &mut E,
    skills: &Skills<S, G, N>,
    config: &TrainConfig,
    mut progress: impl FnMut(&EvalPoint),
) -> DcilRun<S>
where
    E: GoalEnv<S, G, A>,
{
    let mut trainer = Trainer::new(env, skills, config);
    trainer.run(env, &skills.table, |p| {
        progress(p);
        Flow::Continue
    });
    trainer.finish(env, &skills.table)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::PointMass;
    use dcil_core::Skill;

    /// Two skills on the point mass: (−0.8, 0) → (0, 0) → (0.8, 0).
    fn two_skills() -> SkillTable<2, 2, 4> {
        let skill = |x: f32| Skill {
            start: [x - 0.8, 0.0],
            goal: [x, 0.0],
            eps: 0.05,
            budget: 20,
        };
        SkillTable::new(&[skill(0.0), skill(0.8)]).unwrap()
    }

    #[test]
    fn new_runs_take_their_practice_states_from_the_skills() {
        let table = two_skills();
        let inner = vec![vec![[-0.6, 0.0], [-0.4, 0.1]], vec![[0.2, 0.0]]];
        let skills = Skills {
            table: table.clone(),
            practice: inner,
        };
        let config = TrainConfig::default().without_robust_training();
        let t = Trainer::new(&mut PointMass::new(), &skills, &config);
        assert_eq!(
            t.st.practice,
            vec![vec![-0.6, 0.0, -0.4, 0.1], vec![0.2, 0.0]]
        );
        let bare = Trainer::new(&mut PointMass::new(), &Skills::without_demo(table), &config);
        assert!(bare.st.practice.is_empty());
        // The first rollout starts where it did before practice states came with the skills.
        assert_eq!(t.st.env_state, bare.st.env_state);
    }

    #[test]
    fn practice_resets_start_a_broken_links_skill_inside_its_piece_and_count_nothing() {
        let table = two_skills();
        let inner = vec![vec![[-0.6, 0.0], [-0.4, 0.1]], vec![[0.2, 0.0]]];
        let mut config = TrainConfig::default().without_robust_training();
        config.dcil.practice_resets = 1.0;
        let mut env = PointMass::new();
        let skills = Skills {
            table: table.clone(),
            practice: inner.clone(),
        };
        let mut t = Trainer::new(&mut env, &skills, &config);
        let st = &mut t.st;
        // While skill 0's link works, every rollout starts at its skill's start.
        for _ in 0..200 {
            st.start_rollout(&mut env, table.skills(), &config);
            assert!(!st.practicing);
            assert_eq!(*env.state(), table.skills()[st.skill].start);
        }
        // Skill 1 solved on its own, never from skill 0's arrivals: the link is broken.
        for _ in 0..20 {
            st.stats.record(0, true);
            st.stats.record(1, true);
            st.stats.record_link(0, false);
        }
        assert!(st.stats.link_broken(0));
        let mut seen = [0; 2];
        for _ in 0..400 {
            st.start_rollout(&mut env, table.skills(), &config);
            if st.skill == 0 {
                assert!(st.practicing);
                assert_eq!(st.scale, 1.0, "the policy's own noise");
                let i = inner[0].iter().position(|s| s == env.state()).unwrap();
                seen[i] += 1;
            } else {
                assert!(!st.practicing);
                assert_eq!(*env.state(), table.skills()[1].start);
            }
        }
        assert!(seen.iter().all(|&n| n > 20), "{seen:?}");
        // Off: the demonstrated start, and no draw from the random stream.
        let mut off = TrainConfig::default().without_robust_training();
        (off.dcil.practice_resets, off.dcil.practice_unsolved) = (0.0, false);
        let rng = st.rng.clone();
        let mut again = st.rng.clone();
        st.start_rollout(&mut env, table.skills(), &off);
        let _ = select(&st.stats, &mut again, &off, table.len());
        assert_eq!(st.rng, again);
        assert!(!st.practicing);
        assert_ne!(st.rng, rng);
    }

    #[test]
    fn practice_unsolved_also_starts_a_stuck_skill_inside_its_piece() {
        let table = two_skills();
        let inner = vec![vec![[-0.6, 0.0]], vec![[0.2, 0.0]]];
        let mut config = TrainConfig::default().without_robust_training();
        config.dcil.practice_resets = 1.0;
        config.dcil.practice_unsolved = false;
        config.dcil.explore_double_after = 5;
        let mut env = PointMass::new();
        let skills = Skills {
            table: table.clone(),
            practice: inner.clone(),
        };
        let mut t = Trainer::new(&mut env, &skills, &config);
        let st = &mut t.st;
        // Skill 0 failed 5 times in a row, skill 1 never tried (unsolved, not stuck).
        for _ in 0..5 {
            st.stats.record(0, false);
        }
        let mut practised = |config: &TrainConfig, st: &mut State<2, 2, 2>| {
            let mut n = [0; 2];
            for _ in 0..200 {
                st.start_rollout(&mut env, table.skills(), config);
                n[st.skill] += usize::from(st.practicing);
            }
            n
        };
        assert_eq!(practised(&config, st), [0, 0]);
        config.dcil.practice_unsolved = true;
        let n = practised(&config, st);
        assert!(n[0] > 20 && n[1] == 0, "{n:?}");
    }

    /// A point mass whose own start perturbation moves it by 0.01·scale in x, counted.
    struct Nudged {
        inner: PointMass,
        nudges: usize,
    }

    impl GoalEnv<2, 2, 2> for Nudged {
        const POLICY_HIDDEN: [usize; 2] = [64, 64];
        fn goal_space(&self) -> &dcil_core::GoalSpace<2, 2> {
            self.inner.goal_space()
        }
        fn action_bounds(&self) -> &dcil_core::ActionBounds<2> {
            self.inner.action_bounds()
        }
        fn reset_to(&mut self, state: &[f32; 2]) {
            self.inner.reset_to(state);
        }
        fn step(&mut self, action: &[f32; 2]) {
            self.inner.step(action);
        }
        fn state(&self) -> &[f32; 2] {
            self.inner.state()
        }
        fn start_perturbation(&self) -> Option<&'static str> {
            Some("x + 0.01")
        }
        fn perturb_start(&mut self, scale: f32, _rng: &mut impl rand_core::Rng) -> bool {
            let mut s = *self.inner.state();
            s[0] += 0.01 * scale;
            self.inner.reset_to(&s);
            self.nudges += 1;
            true
        }
    }

    #[test]
    fn the_environments_start_perturbation_moves_every_reset_to_a_demonstrated_start() {
        let table: SkillTable<2, 2, 4> = SkillTable::new(&[Skill {
            start: [-0.5, 0.0],
            goal: [0.5, 0.0],
            eps: 0.05,
            budget: 5,
        }])
        .unwrap();
        let nudges = |scale: f32| {
            let mut config = TrainConfig::default().without_robust_training();
            (config.dcil.max_steps, config.sac.learning_starts) = (40, 1_000);
            config.dcil.start_perturb = scale;
            let mut env = Nudged {
                inner: PointMass::new(),
                nudges: 0,
            };
            let mut t = Trainer::new(&mut env, &Skills::without_demo(table.clone()), &config);
            let _ = t.run(&mut env, &table, |_| Flow::Continue);
            (env.nudges, t.st.attempts)
        };
        let (none, _) = nudges(0.0);
        assert_eq!(none, 0);
        // Every rollout of the one skill times out at its start: each began with a nudge.
        let (n, attempts) = nudges(1.0);
        assert!(
            n >= 8 && n as u64 >= u64::from(attempts),
            "{n} nudges, {attempts} attempts"
        );
    }

    #[test]
    fn practice_rollouts_and_the_entries_they_lead_to_stay_out_of_the_statistics() {
        // Skill 0's goal 0.3 wide: one step of at most 0.14 from its centre reaches it. Skill
        // 1's budget is one step, which cannot reach its goal 0.8 away.
        let skill = |x: f32, budget| Skill {
            start: [x - 0.8, 0.0],
            goal: [x, 0.0],
            eps: 0.3,
            budget,
        };
        let table: SkillTable<2, 2, 4> = SkillTable::new(&[skill(0.0, 20), skill(0.8, 1)]).unwrap();
        let mut config = TrainConfig::default().without_robust_training();
        config.dcil.practice_resets = 1.0;
        config.dcil.max_steps = 2;
        config.sac.learning_starts = 10;
        // Two steps: skill 0 from its goal's centre succeeds and overshoots, skill 1 times out.
        let stats_after = |practicing: bool| {
            let mut env = PointMass::new();
            let mut t = Trainer::new(&mut env, &Skills::without_demo(table.clone()), &config);
            (t.st.skill, t.st.practicing, t.st.overshot) = (0, practicing, false);
            env.reset_to(&[0.0, 0.0]);
            t.st.env_state = *env.state();
            t.st.env_snapshot = env.snapshot();
            let _ = t.run(&mut env, &table, |_| Flow::Continue);
            assert_eq!((t.st.attempts, t.st.successes), (2, 1));
            format!("{:?}", t.st.stats)
        };
        let mut want = SkillStats::new(2, stats_window(&config));
        // Skill 1's own attempt counts either way (it started where the chain entered it).
        want.record(1, false);
        assert_eq!(stats_after(true), format!("{want:?}"));
        want.record(0, true);
        want.record_link(0, false);
        assert_eq!(stats_after(false), format!("{want:?}"));
    }
}
