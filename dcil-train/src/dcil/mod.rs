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

use dcil_core::{GoalEncoding, SkillTable, TimeoutRule};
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
use crate::sac::{Batch, Sac};

mod bonus;
mod stats;

use bonus::BonusWork;
use stats::SkillStats;

/// The form of the chaining reward of a real success of a non-final skill (when the ablation
/// keeps the bonus on).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BonusForm {
    /// The paper: `1 + V'(s', g_{i+1})`, with V' the min of the target critics at the
    /// deterministic action.
    Paper,
    /// The reference code at HEAD: `r + 1 + tanh(V'(s', g_{i+1}) − V'(s_{i+1}, g_{i+1}))`, with
    /// s_{i+1} the next skill's demonstrated start.
    Bounded,
}

/// How the next training skill is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Selection {
    /// The paper: fitness-proportionate on the inverse success ratio over the last
    /// [`DcilConfig::selection_window`] tries (weight 10 when the ratio is ≤ 0.1), uniform until
    /// every skill has been tried.
    Inverse,
    /// Uniform over the skills (the reference code in the maze).
    Uniform,
}

/// DCIL's loop: how long, how skills are chosen and explored, the bonus's form, evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DcilConfig {
    /// Env steps at most.
    pub max_steps: u64,
    /// Evaluate the chain every this many env steps.
    pub eval_every: u64,
    /// Stop at the first evaluation that chains every skill.
    pub early_stop: bool,
    /// The chaining bonus's form.
    pub bonus: BonusForm,
    /// Skill selection.
    pub selection: Selection,
    /// Window of the per-skill success ratios (selection and exploration; 1 with uniform
    /// selection).
    pub selection_window: usize,
    /// Clip of the normalised observations.
    pub norm_clip: f32,
    /// What evaluation does when a skill times out.
    pub eval_timeout: TimeoutRule,
    /// How the goal enters the policy input. Relative goals (`goal − p_G(state)`) are a
    /// deviation from the paper's absolute goals: one manoeuvre then serves every skill.
    pub goal_encoding: GoalEncoding,
    /// Polyak rate of an exponential moving average of the actor's parameters, updated after
    /// every gradient step; when above 0, evaluations, checkpoints and the returned policy use
    /// the average instead of the latest parameters.
    pub actor_ema: f32,
    /// Training rollouts of a skill whose windowed success ratio is at most 0.1 (the skills the
    /// inverse-success selection weighs most) draw actions with the policy's std multiplied by
    /// this (1: the policy's own noise).
    pub explore_unsolved: f32,
    /// A skill still unsolved after this many attempts in a row explores with twice
    /// `explore_unsolved` (0: never).
    pub explore_double_after: u32,
    /// Also explore (as an unsolved skill) a solved skill whose successes do not lead on: the
    /// next skill, entered by overshoot from where this one ends, succeeded in at most 10 % of
    /// the last window of such entries while it is itself solved. This is the chain's own
    /// failure mode: a goal reached with a heading from which the next goal is out of reach.
    pub explore_links: bool,
}

impl Default for DcilConfig {
    /// What `docs/maze.md` lists, with the paper's or the reference code's value where they
    /// have one and the measured choice (`docs/results.md`) where dcil deviates.
    fn default() -> Self {
        Self {
            max_steps: 100_000,
            eval_every: 100,
            early_stop: true,
            bonus: BonusForm::Paper,
            selection: Selection::Inverse,
            selection_window: 20,
            norm_clip: 10.0,
            eval_timeout: TimeoutRule::Continue,
            goal_encoding: GoalEncoding::Relative,
            actor_ema: 0.0,
            explore_unsolved: 3.0,
            explore_double_after: 200,
            explore_links: true,
        }
    }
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

/// Trains a DCIL policy on `env` for the skills of `table` (resetting to their starts).
/// `progress` is called after every evaluation.
pub fn train<E, const S: usize, const G: usize, const A: usize, const N: usize>(
    env: &mut E,
    table: &SkillTable<S, G, N>,
    config: &TrainConfig,
    mut progress: impl FnMut(&EvalPoint),
) -> DcilRun<S>
where
    E: GoalEnv<S, G, A>,
{
    let t0 = Instant::now();
    let (sc, cfg) = (&config.sac, &config.dcil);
    let skills = table.skills();
    let n_skills = skills.len();
    let overshoot = config.ablation.overshoot;
    let chaining_bonus = config.ablation.chaining_bonus.then_some(cfg.bonus);
    let od = S + G;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(config.seed);
    let mut sac = Sac::new(sc.clone(), od, A, E::POLICY_HIDDEN, &mut rng);
    let mut norm = RunningNorm::new(od, cfg.norm_clip);
    let mut buffer = ReplayBuffer::<S, G, A>::new(sc.buffer_size);
    let mut raw = RawBatch::default();
    let mut batch = Batch::new(sc.batch_size, od, A);
    let mut bonus = BonusWork::new(sc.batch_size, od);
    let space = *env.goal_space();
    let codec = InputCodec {
        space,
        encoding: cfg.goal_encoding,
    };
    let mut stats = SkillStats::new(
        n_skills,
        match cfg.selection {
            Selection::Inverse => cfg.selection_window.max(1),
            Selection::Uniform => 1,
        },
    );
    let select = |stats: &SkillStats, rng: &mut Xoshiro256PlusPlus| match cfg.selection {
        Selection::Inverse => stats.select(rng),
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
    let mut ema = (cfg.actor_ema > 0.0).then(|| (cfg.actor_ema, sac.actor().params().to_vec()));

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
        if step <= sc.learning_starts {
            a.iter_mut()
                .for_each(|v| *v = 2.0 * uniform_f32(&mut rng) - 1.0);
        } else {
            sac.act_stochastic_scaled(&obs, &mut rng, scale, &mut a);
        }
        env.step(&env.action_bounds().scale(&a));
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
            overshot = success && overshoot && skill + 1 < n_skills;
            if overshot {
                skill += 1;
            } else {
                skill = select(&stats, &mut rng);
                env.reset_to(&skills[skill].start);
            }
            scale = stats.explore_scale(skill, cfg);
        }
        if step > sc.learning_starts {
            for _ in 0..sc.gradient_steps {
                buffer.sample(sc.batch_size, &config.her, &space, &mut rng, &mut raw);
                fill_batch(&raw, &codec, &norm, &mut batch);
                if let Some(form) = chaining_bonus {
                    bonus.apply(
                        form,
                        &config.her,
                        &raw,
                        skills,
                        &codec,
                        &norm,
                        &mut sac,
                        &mut batch,
                    );
                }
                last_update = sac.update(&batch, &mut rng);
                if let Some((tau, e)) = ema.as_mut() {
                    for (e, p) in e.iter_mut().zip(sac.actor().params()) {
                        *e += *tau * (p - *e);
                    }
                }
            }
        }
        if step % cfg.eval_every.max(1) == 0 {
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
                if cfg.early_stop {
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
