//! One training job: configuration → demonstration → skills → DCIL training → evaluation →
//! blob, as plain data ([`Outcome`]). Writing it anywhere is the caller's business.

use std::sync::atomic::{AtomicBool, Ordering};

use dcil_core::{ChainEvent, SkillTable};
use dcil_maze::env::DubinsMaze;
use dcil_maze::policy::{self, STATE};
use dcil_train::config::{EnvName, TrainConfig, Variant};
use dcil_train::dcil::{EvalPoint, Flow, Stop, Trainer};
use dcil_train::demo::Demo;
use dcil_train::env::GoalEnv;
use dcil_train::{export, skills};
use serde::{Deserialize, Serialize};

/// The summary printed as JSON (and kept in a sweep's records).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Summary {
    /// The final chained evaluation reached the last goal.
    pub chain_success: bool,
    /// The final chained evaluation reached every goal, none after a timeout.
    #[serde(default)]
    pub chain_strict: bool,
    /// Env steps taken.
    pub env_steps: u64,
    /// Env steps at the first full chain.
    pub env_steps_to_first_chain: Option<u64>,
    /// Wall seconds at the first full chain.
    pub wall_seconds_to_first_chain: Option<f64>,
    /// Wall seconds of training.
    pub wall_seconds: f64,
    /// Env steps per second (evaluations included).
    pub env_steps_per_second: f64,
    /// Skills reached in the final chained evaluation.
    pub skills_reached: usize,
    /// Skills in the chain.
    pub skills_total: usize,
    /// Highest zone (1–23) of the final chained evaluation.
    pub max_zone: u8,
    /// Env steps at the evaluation whose policy was exported (the first full chain, else the
    /// best chain seen).
    pub policy_from_step: u64,
    /// The training seed.
    pub seed: u64,
    /// The demonstration ("rrt:D" or the file).
    pub demo: String,
    /// Which ablation.
    pub variant: Variant,
    /// Updates rolled back because they left a loss or a parameter non-finite.
    #[serde(default)]
    pub divergences: u32,
    /// Training was stopped because updates kept diverging (the policy is the best evaluated).
    #[serde(default)]
    pub diverged: bool,
    /// The run directory, when one was written.
    pub out: Option<String>,
}

/// A finished job.
#[derive(Debug)]
pub struct Outcome {
    /// The summary.
    pub summary: Summary,
    /// Every evaluation.
    pub evals: Vec<EvalPoint>,
    /// The policy blob.
    pub blob: Vec<u8>,
    /// The demonstration.
    pub demo: Demo<STATE>,
}

/// The demonstration a configuration names, with errors that name the file.
pub fn load_demo(c: &TrainConfig) -> Result<Demo<STATE>, String> {
    match (c.env.name, &c.env.demo) {
        (EnvName::Maze, Some(p)) => {
            let d = dcil_train::demo::load(p, &policy::STATE_NAMES).map_err(|e| e.to_string())?;
            dcil_maze::env::check_demo(&d).map_err(|e| format!("{}: {e}", p.display()))?;
            Ok(d)
        }
        (EnvName::Maze, None) => {
            dcil_maze::rrt::demo(c.env.demo_seed, &Default::default()).map_err(|e| e.to_string())
        }
        (EnvName::Fetch, _) => Err(
            "the Fetch task trains with `cargo run --release -p dcil-fetch --features train --example fetch_dcil` (docs/fetch.md)".to_owned(),
        ),
    }
}

/// How a summary names the demonstration.
pub fn demo_name(c: &TrainConfig) -> String {
    match &c.env.demo {
        Some(p) => p.display().to_string(),
        None => format!("rrt:{}", c.env.demo_seed),
    }
}

/// What a long job is told and tells.
pub struct Control<'a> {
    /// Save a checkpoint every this many env steps (0: never), at the first evaluation past.
    pub checkpoint_every: u64,
    /// Go on from this checkpoint.
    pub resume: Option<Vec<u8>>,
    /// Set (by Ctrl-C) to stop at the next evaluation, after a checkpoint.
    pub stop: &'a AtomicBool,
    /// Sees every evaluation (on a resumed run, the earlier ones first) and the skill count.
    pub on_eval: &'a mut dyn FnMut(&EvalPoint, usize) -> Result<(), String>,
    /// Stores a checkpoint.
    pub save: &'a mut dyn FnMut(&[u8]) -> Result<(), String>,
}

impl std::fmt::Debug for Control<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Control")
            .field("checkpoint_every", &self.checkpoint_every)
            .field("resume", &self.resume.as_ref().map(Vec::len))
            .finish_non_exhaustive()
    }
}

/// How a job ended.
#[derive(Debug)]
pub enum Ended {
    /// Trained and exported.
    Done(Box<Outcome>),
    /// Stopped on request, after a checkpoint at this many env steps.
    Stopped(u64),
}

/// Runs a job in one go; `progress` sees every evaluation and the number of skills.
pub fn run(
    c: &TrainConfig,
    mut progress: impl FnMut(&EvalPoint, usize),
) -> Result<Outcome, String> {
    let never = AtomicBool::new(false);
    let mut on_eval = |p: &EvalPoint, n: usize| {
        progress(p, n);
        Ok(())
    };
    let ctl = Control {
        checkpoint_every: 0,
        resume: None,
        stop: &never,
        on_eval: &mut on_eval,
        save: &mut |_| Ok(()),
    };
    match run_with(c, prepare(c)?, ctl)? {
        Ended::Done(o) => Ok(*o),
        Ended::Stopped(at) => Err(format!("stopped at {at} env steps")),
    }
}

/// A job's demonstration and skills: everything about its input that can fail, checked before
/// the first env step.
#[derive(Debug)]
pub struct Prepared {
    /// The demonstration.
    pub demo: Demo<STATE>,
    /// Its skills.
    pub table: SkillTable<STATE, { policy::GOAL }, { policy::SKILLS }>,
}

/// Loads and cuts a job's demonstration.
pub fn prepare(c: &TrainConfig) -> Result<Prepared, String> {
    let demo = load_demo(c)?;
    let cut = skills::extract(&demo, &policy::goal_space(), &c.skills)
        .map_err(|e| format!("{}: {e}", demo_name(c)))?;
    let table = cut
        .table()
        .map_err(|e| format!("{}: skill table: {e}", demo_name(c)))?;
    Ok(Prepared { demo, table })
}

/// Runs a prepared job with checkpoints, resume and a stop request.
pub fn run_with(c: &TrainConfig, job: Prepared, ctl: Control<'_>) -> Result<Ended, String> {
    let Prepared { demo, table } = job;
    let mut env = DubinsMaze::new();
    let n = table.len();
    let variant = c.ablation.variant();
    tracing::info!(
        demo = demo_name(c),
        states = demo.states.len(),
        skills = n,
        seed = c.seed,
        variant = variant.name(),
        max_steps = c.dcil.max_steps,
        resumed = ctl.resume.is_some(),
        "training"
    );
    let mut trainer = match &ctl.resume {
        Some(bytes) => Trainer::resume(bytes, c, n).map_err(|e| format!("--resume: {e}"))?,
        None => Trainer::new(&mut env, &table, c),
    };
    for p in trainer.evals() {
        (ctl.on_eval)(p, n)?;
    }
    let every = ctl.checkpoint_every;
    let mut next = trainer.env_steps().saturating_add(every);
    loop {
        let mut failed = None;
        let stop = trainer.run(&mut env, &table, c, |p| {
            tracing::debug!(
                env_steps = p.env_steps,
                skills = p.skills_reached,
                zone = p.max_zone,
                train_success = p.train_success_rate,
                critic_loss = p.last_update.critic_loss,
                "evaluation"
            );
            if let Err(e) = (ctl.on_eval)(p, n) {
                failed = Some(e);
                return Flow::Pause;
            }
            let due = every > 0 && p.env_steps >= next;
            if due || ctl.stop.load(Ordering::SeqCst) {
                Flow::Pause
            } else {
                Flow::Continue
            }
        });
        if let Some(e) = failed {
            return Err(e);
        }
        if stop == Stop::Finished {
            break;
        }
        (ctl.save)(&trainer.checkpoint(c))?;
        if ctl.stop.load(Ordering::SeqCst) {
            return Ok(Ended::Stopped(trainer.env_steps()));
        }
        next = trainer.env_steps().saturating_add(every);
    }
    let run = trainer.finish(&mut env, &table, c);
    if run.divergences > 0 {
        tracing::warn!(
            divergences = run.divergences,
            diverged = run.diverged,
            "updates diverged and were rolled back"
        );
    }
    let blob = export::policy_blob(
        &run.sac,
        &run.norm,
        &table,
        env.goal_space(),
        env.action_bounds(),
        c.dcil.goal_encoding,
        c.seed,
        c.hash(),
    )
    .map_err(|e| e.to_string())?;
    let first_wall = run
        .first_chain
        .and_then(|s| run.evals.iter().find(|e| e.env_steps == s))
        .map(|e| e.wall_seconds);
    let timed_out = run
        .final_run
        .events
        .iter()
        .any(|e| matches!(e, ChainEvent::SkillTimedOut { .. }));
    let summary = Summary {
        chain_success: run.final_run.chain_success,
        chain_strict: run.final_run.chain_success && !timed_out,
        env_steps: run.env_steps,
        env_steps_to_first_chain: run.first_chain,
        wall_seconds_to_first_chain: first_wall,
        wall_seconds: run.wall_seconds,
        env_steps_per_second: run.env_steps as f64 / run.wall_seconds.max(1e-9),
        skills_reached: run.final_run.skills_reached,
        skills_total: n,
        max_zone: run.final_run.max_zone,
        policy_from_step: run.policy_from_step,
        seed: c.seed,
        demo: demo_name(c),
        variant,
        divergences: run.divergences,
        diverged: run.diverged,
        out: None,
    };
    Ok(Ended::Done(Box::new(Outcome {
        summary,
        evals: run.evals,
        blob,
        demo,
    })))
}
