//! One training job: configuration → demonstration → skills → DCIL training → evaluation →
//! blob, as plain data ([`Outcome`]). Writing it anywhere is the caller's business. What differs
//! between environments is behind [`crate::envs`]; this is the engine they share.

use std::fmt::Write as _;

use dcil_core::ChainEvent;
use dcil_train::baselines::Method;
use dcil_train::chain_eval::{self, ChainRun};
use dcil_train::codec::InputCodec;
use dcil_train::config::TrainConfig;
use dcil_train::dcil::{DcilRun, Trainer};
use dcil_train::env::GoalEnv;
use dcil_train::export;
use dcil_train::run::EvalPoint;
pub use dcil_train::run::{Control, Pausable, Paused, drive};
use dcil_train::skills::Skills;

pub use crate::record::{Int8Summary, Summary};

/// A finished job.
#[derive(Debug)]
pub struct Outcome {
    /// The summary.
    pub summary: Summary,
    /// Every evaluation.
    pub evals: Vec<EvalPoint>,
    /// The policy blob.
    pub blob: Vec<u8>,
    /// The int8 policy blob (empty for a baseline).
    pub int8_blob: Vec<u8>,
    /// The environment's own data of the run (the demonstration, the final chained run), for
    /// the run directory's files and figures.
    pub data: Box<dyn crate::envs::RunData>,
}

/// How a summary names the demonstration: its file, or the environment's name for the one it
/// generates ("rrt:1", "expert:2"), with the variations applied to it.
pub fn demo_name(c: &TrainConfig) -> String {
    let e = &c.env;
    let mut name = match &e.demo {
        Some(p) => p.display().to_string(),
        None => crate::envs::of(&e.name).map_or_else(
            |_| format!("seed {}", e.demo_seed),
            |env| env.generated_name(c),
        ),
    };
    if e.demo_jitter > 0.0 {
        let _ = write!(name, "+jitter{}", e.demo_jitter);
    }
    if e.demo_smooth > 0 {
        let _ = write!(name, "+smooth{}", e.demo_smooth);
    }
    name
}

/// How a job ended.
#[derive(Debug)]
pub enum Ended {
    /// Trained and exported.
    Done(Box<Outcome>),
    /// Stopped on request, after a checkpoint at this many env steps.
    Stopped(u64),
}

/// A digest of demonstration states (their f32 bits, FNV-1a): what a run trains on, so that a
/// resumed run can tell that its demonstration changed.
pub fn states_digest<const N: usize>(states: &[[f32; N]]) -> u64 {
    let mut bytes = Vec::with_capacity(states.len() * N * 4 + 8);
    bytes.extend_from_slice(&(N as u64).to_le_bytes());
    for v in states.iter().flatten() {
        bytes.extend_from_slice(&v.to_bits().to_le_bytes());
    }
    dcil_train::export::fnv1a(&bytes)
}

/// A job's demonstration and skills, checked before the first env step.
pub type Prepared = Box<dyn crate::envs::Prepared>;

/// The bytes of memory this machine has for a run: `MemAvailable` of /proc/meminfo (where it
/// can be read), or none known.
pub fn memory_available() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let kb: u64 = text
        .lines()
        .find_map(|l| l.strip_prefix("MemAvailable:"))?
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    Some(kb.saturating_mul(1024))
}

/// Refuses settings whose run would not fit in memory (`TrainConfig::memory_estimate`
/// against what `available` says this machine has), with both figures.
pub fn check_memory(c: &TrainConfig, available: Option<u64>) -> Result<u64, String> {
    let (s, g, a) = crate::envs::of(&c.env.name)?.dims();
    let need = c.memory_estimate(s, g, a);
    let gb = |b: u64| b as f64 / 1e9;
    match available {
        Some(have) if need > have => Err(format!(
            "these settings need about {:.1} GB of memory (sac.buffer_size {}, sac.critic_hidden {:?}, sac.batch_size {}); this machine has {:.1} GB available",
            gb(need),
            c.sac.buffer_size,
            c.sac.critic_hidden,
            c.sac.batch_size,
            gb(have)
        )),
        _ => Ok(need),
    }
}

/// Loads and cuts a job's demonstration, after checking that its run fits in memory.
pub fn prepare(c: &TrainConfig) -> Result<Prepared, String> {
    check_memory(c, memory_available())?;
    let env = crate::envs::of(&c.env.name)?;
    if c.method != Method::Dcil && !env.runs_baselines() {
        return Err(format!(
            "--method {}: the baselines run on the maze (the paper's Figure 6); {:?} trains dcil",
            c.method.name(),
            c.env.name
        ));
    }
    if let Some(g) = &c.env.goal
        && !env.goal_spaces().contains(&g.as_str())
    {
        return Err(match env.goal_spaces() {
            [] => format!(
                "--goal {g}: {} has one goal space (leave env.goal out)",
                c.env.name
            ),
            names => format!(
                "--goal {g}: {}'s goal spaces are {}",
                c.env.name,
                names.join(", ")
            ),
        });
    }
    env.prepare(c)
}

/// Runs a prepared job with checkpoints, resume and a stop request; its checkpoints are sealed
/// to its demonstration's digest.
pub fn run_with(c: &TrainConfig, job: Prepared, ctl: Control<'_>) -> Result<Ended, String> {
    let c = TrainConfig {
        input_digest: job.digest(),
        ..c.clone()
    };
    let Control {
        checkpoint_every,
        resume,
        stop,
        on_eval,
        save,
    } = ctl;
    // Every evaluation in the log too (`-vv`).
    let mut logged = |p: &EvalPoint, n: usize| {
        tracing::debug!(
            env_steps = p.env_steps,
            skills = p.skills_reached,
            zone = p.max_zone,
            train_success = p.train_success_rate,
            critic_loss = p.last_update.critic_loss,
            "evaluation"
        );
        on_eval(p, n)
    };
    let ended = job.run(
        &c,
        Control {
            checkpoint_every,
            resume,
            stop,
            on_eval: &mut logged,
            save,
        },
    )?;
    Ok(match ended {
        Ended::Done(mut o) if !o.blob.is_empty() => {
            o.summary.robustness =
                robustness(crate::envs::of(&c.env.name)?, &c, &o.blob, &o.int8_blob)?;
            Ended::Done(o)
        }
        other => other,
    })
}

/// The exported policies' chains under the environment's robustness noise
/// ([`crate::envs::Environment::robustness_noise`]), f32 and int8; `None` where it has none.
fn robustness(
    env: &dyn crate::envs::Environment,
    c: &TrainConfig,
    blob: &[u8],
    int8_blob: &[u8],
) -> Result<Option<crate::record::Robustness>, String> {
    let Some(noise) = env.robustness_noise() else {
        return Ok(None);
    };
    let at = crate::blob::BlobAt {
        dir: None,
        config: Some(c),
    };
    let blobs: Vec<&[u8]> = [blob, int8_blob]
        .into_iter()
        .filter(|b| !b.is_empty())
        .collect();
    // Both forms in one call (an environment loads what it needs for them once). A chain goes
    // on past a timeout, so each run gives both counts: a run without a timeout runs the same
    // ticks under either rule.
    let mut counts = env
        .noisy_chains(&blobs, &at, noise, 0.0, dcil_core::TimeoutRule::Continue)?
        .into_iter()
        .map(|n| (n.strict, n.full));
    let f32_counts = if blob.is_empty() { None } else { counts.next() };
    let int8_counts = if int8_blob.is_empty() {
        None
    } else {
        counts.next()
    };
    Ok(Some(crate::record::Robustness {
        runs: noise.runs,
        seed: noise.seed,
        noise: crate::blob::describe_in(env, &noise),
        f32_strict: f32_counts.map_or(0, |c| c.0),
        int8_strict: int8_counts.map(|c| c.0),
        f32_task: f32_counts.map(|c| c.1),
        int8_task: int8_counts.map(|c| c.1),
    }))
}

/// A trained and exported policy.
pub struct Trained<const S: usize> {
    /// What training measured.
    pub run: DcilRun<S>,
    /// The policy blob.
    pub blob: Vec<u8>,
    /// The same policy quantised to int8, calibrated as `dcil.int8_calibration` says.
    pub int8_blob: Vec<u8>,
    /// The int8 policy's chained run (the same rule as the final evaluation's).
    pub int8_run: ChainRun<S>,
}

/// How [`train_in`] ended.
pub enum TrainEnd<const S: usize> {
    /// Trained and exported.
    Trained(Box<Trained<S>>),
    /// Stopped on request, after a checkpoint at this many env steps.
    Stopped(u64),
}

/// DCIL in `env` on `skills`, with checkpoints, resume and a stop request.
pub fn train_in<E, const S: usize, const G: usize, const A: usize, const N: usize>(
    c: &TrainConfig,
    env: &mut E,
    skills: &Skills<S, G, N>,
    demo_states: usize,
    mut ctl: Control<'_>,
) -> Result<TrainEnd<S>, String>
where
    E: GoalEnv<S, G, A>,
{
    if c.dcil.start_perturb > 0.0 && env.start_perturbation().is_none() {
        return Err(format!(
            "dcil.start_perturb: {} has no start perturbation of its own (dcil.start_noise moves its starts)",
            c.env.name
        ));
    }
    let table = &skills.table;
    let n = table.len();
    let variant = c.ablation.variant();
    tracing::info!(
        demo = demo_name(c),
        states = demo_states,
        skills = n,
        seed = c.seed,
        variant = variant.name(),
        max_steps = c.dcil.max_steps,
        resumed = ctl.resume.is_some(),
        "training"
    );
    let trainer = match &ctl.resume {
        Some(bytes) => Trainer::resume(bytes, c, n).map_err(|e| format!("--resume: {e}"))?,
        None => Trainer::new(env, skills, c),
    };
    let mut job = dcil_train::dcil::Job {
        trainer,
        env,
        table,
    };
    if let Paused::Stopped(at) = drive(&mut job, &mut ctl, n)? {
        return Ok(TrainEnd::Stopped(at));
    }
    let dcil_train::dcil::Job { trainer, env, .. } = job;
    let run = trainer.finish(env, table);
    if run.divergences > 0 {
        tracing::warn!(
            divergences = run.divergences,
            diverged = run.diverged,
            "updates diverged and were rolled back"
        );
    }
    let src = export::BlobSource {
        sac: &run.sac,
        norm: &run.norm,
        table,
        space: env.goal_space(),
        bounds: env.action_bounds(),
        encoding: c.dcil.goal_encoding,
        seed: c.seed,
        config_hash: c.hash(),
    };
    let blob = export::policy_blob(&src).map_err(|e| e.to_string())?;
    let codec = InputCodec {
        space: *env.goal_space(),
        encoding: c.dcil.goal_encoding,
    };
    let q = export::quantize::<S, G, A>(&run.sac, &run.norm, &codec, &run.calibration)
        .map_err(|e| e.to_string())?;
    let int8_blob = export::int8_policy_blob(&src, &q).map_err(|e| e.to_string())?;
    let int8_run =
        chain_eval::evaluate_int8(env, table, &codec, c.dcil.eval_timeout, &q, &run.norm);
    Ok(TrainEnd::Trained(Box::new(Trained {
        run,
        blob,
        int8_blob,
        int8_run,
    })))
}

impl Int8Summary {
    /// The summary of `t`'s int8 policy.
    pub fn of<const S: usize>(t: &Trained<S>) -> Self {
        Self {
            chain_success: t.int8_run.task_done,
            chain_strict: t.int8_run.strict(),
            skills_reached: t.int8_run.skills_reached,
            max_zone: t.int8_run.max_zone,
            bytes: t.int8_blob.len(),
            f32_bytes: t.blob.len(),
        }
    }
}

/// The summary of a finished run.
pub fn summarize<const S: usize>(
    c: &TrainConfig,
    run: &DcilRun<S>,
    skills_total: usize,
    box_placed: Option<bool>,
) -> Summary {
    let first_wall = run
        .first_chain
        .and_then(|s| run.evals.iter().find(|e| e.env_steps == s))
        .map(|e| e.wall_seconds);
    let timed_out = run
        .final_run
        .events
        .iter()
        .any(|e| matches!(e, ChainEvent::SkillTimedOut { .. }));
    Summary {
        record: crate::record::RECORD_VERSION,
        chain_success: run.final_run.task_done,
        chain_strict: run.final_run.task_done && !timed_out,
        env_steps: run.env_steps,
        env_steps_to_first_chain: run.first_chain,
        wall_seconds_to_first_chain: first_wall,
        env_steps_to_first_strict_chain: run.first_strict_chain,
        wall_seconds: run.wall_seconds,
        env_steps_per_second: run.env_steps as f64 / run.wall_seconds.max(1e-9),
        skills_reached: run.final_run.skills_reached,
        skills_total,
        max_zone: run.final_run.max_zone,
        box_placed,
        policy_from_step: run.policy_from_step,
        wall_seconds_to_policy: run
            .evals
            .iter()
            .find(|e| e.env_steps == run.policy_from_step)
            .map(|e| e.wall_seconds),
        robust_stop: (c.dcil.robust_runs > 0).then(|| crate::record::RobustStop {
            measurements: run.robust.len(),
            runs: c.dcil.robust_runs,
            f32_strict: run.robust_policy.map(|p| p.f32_strict),
            int8_strict: run.robust_policy.and_then(|p| p.int8_strict),
            met: run
                .robust_policy
                .is_some_and(|p| p.meets(c.dcil.robust_target)),
        }),
        seed: c.seed,
        demo: demo_name(c),
        variant: c.ablation.variant(),
        method: Method::Dcil,
        divergences: run.divergences,
        diverged: run.diverged,
        int8: None,
        robustness: None,
        out: None,
    }
}
