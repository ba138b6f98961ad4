//! One training job: configuration → demonstration → skills → DCIL training → evaluation →
//! blob, as plain data ([`Outcome`]). Writing it anywhere is the caller's business.

use dcil_core::ChainEvent;
use dcil_maze::env::DubinsMaze;
use dcil_maze::policy::{self, STATE};
use dcil_train::config::{EnvName, TrainConfig, Variant};
use dcil_train::dcil::{self, EvalPoint};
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
    }
}

/// How a summary names the demonstration.
pub fn demo_name(c: &TrainConfig) -> String {
    match &c.env.demo {
        Some(p) => p.display().to_string(),
        None => format!("rrt:{}", c.env.demo_seed),
    }
}

/// Runs a job; `progress` sees every evaluation and the number of skills.
pub fn run(
    c: &TrainConfig,
    mut progress: impl FnMut(&EvalPoint, usize),
) -> Result<Outcome, String> {
    let demo = load_demo(c)?;
    let mut env = DubinsMaze::new();
    let cut = skills::extract(&demo, env.goal_space(), &c.skills)
        .map_err(|e| format!("{}: {e}", demo_name(c)))?;
    let table = cut
        .table::<{ policy::SKILLS }>()
        .map_err(|e| format!("{}: skill table: {e}", demo_name(c)))?;
    let n = table.len();
    let variant = c.ablation.variant();
    tracing::info!(
        demo = demo_name(c),
        states = demo.states.len(),
        skills = n,
        seed = c.seed,
        variant = variant.name(),
        max_steps = c.dcil.max_steps,
        "training"
    );
    let run = dcil::train(&mut env, &table, c, |p| {
        tracing::debug!(
            env_steps = p.env_steps,
            skills = p.skills_reached,
            zone = p.max_zone,
            train_success = p.train_success_rate,
            critic_loss = p.last_update.critic_loss,
            "evaluation"
        );
        progress(p, n)
    });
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
        out: None,
    };
    Ok(Outcome {
        summary,
        evals: run.evals,
        blob,
        demo,
    })
}
