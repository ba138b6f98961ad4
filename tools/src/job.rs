//! One DCIL job on the Dubins maze: demonstration → skills → training → evaluation → blob.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use dcil_train::dcil::{self, Bonus, DcilConfig, EvalPoint};
use dcil_train::demo::{self, Demo};
use dcil_train::env::{DubinsMaze, GoalEnv};
use dcil_train::export;
use dcil_train::skills::{self, SkillCut};
use serde::{Deserialize, Serialize};

/// The paper's ablations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Variant {
    /// Overshoot and chaining bonus.
    Full,
    /// Chaining bonus only.
    NoOvershoot,
    /// Overshoot only.
    NoBonus,
    /// Neither.
    Neither,
}

impl Variant {
    /// The variant's name as on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Full => "full",
            Self::NoOvershoot => "no-overshoot",
            Self::NoBonus => "no-bonus",
            Self::Neither => "neither",
        }
    }
}

/// Where the demonstration comes from.
#[derive(Debug, Clone)]
pub enum DemoSource {
    /// The seeded RRT.
    Rrt(u64),
    /// A CSV or JSON file.
    File(PathBuf),
}

/// Everything a job needs.
#[derive(Debug, Clone)]
pub struct Job {
    /// Demonstration.
    pub demo: DemoSource,
    /// Skill cut.
    pub cut: SkillCut,
    /// Training settings (seed included).
    pub dcil: DcilConfig,
}

/// The summary printed as JSON (and kept in a sweep's records).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Summary {
    /// The final chained evaluation reached the last goal.
    pub chain_success: bool,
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
    pub demo: Demo<3>,
}

/// Applies an ablation to a configuration.
pub fn apply_variant(cfg: &mut DcilConfig, v: Variant, bonus: Bonus) {
    cfg.overshoot = matches!(v, Variant::Full | Variant::NoBonus);
    cfg.bonus = if matches!(v, Variant::Full | Variant::NoOvershoot) {
        bonus
    } else {
        Bonus::Off
    };
}

/// The demonstration of a job.
pub fn load_demo(src: &DemoSource) -> Result<Demo<3>, String> {
    match src {
        DemoSource::Rrt(seed) => {
            demo::rrt_maze_demo(*seed, &Default::default()).map_err(|e| e.to_string())
        }
        DemoSource::File(p) => demo::load::<3>(p).map_err(|e| e.to_string()),
    }
}

/// Runs a job; `progress` sees every evaluation.
pub fn run(
    job: &Job,
    variant: Variant,
    progress: impl FnMut(&EvalPoint, usize),
) -> Result<Outcome, String> {
    let demo = load_demo(&job.demo)?;
    let mut env = DubinsMaze::new();
    let sk = skills::extract(&demo, env.goal_space(), &job.cut).map_err(|e| e.to_string())?;
    let table = skills::table::<3, 2, { dcil_core::format::MAX_SKILLS }>(&demo, &sk)
        .map_err(|e| format!("skill table: {e:?}"))?;
    let n = sk.len();
    tracing::info!(
        demo = ?job.demo,
        states = demo.states.len(),
        skills = n,
        seed = job.dcil.seed,
        variant = variant.name(),
        max_steps = job.dcil.max_steps,
        "training"
    );
    let mut progress = progress;
    let run = dcil::train(&mut env, &sk, &table, &job.dcil, |p| {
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
    let config_hash =
        export::fnv1a(format!("{:?}{:?}{:?}", job.demo, job.cut, job.dcil).as_bytes());
    let blob = export::policy_blob(
        &run.sac,
        &run.norm,
        &table,
        env.goal_space(),
        env.action_bounds(),
        job.dcil.goal_encoding,
        job.dcil.seed,
        config_hash,
    )
    .map_err(|e| e.to_string())?;
    let first_wall = run
        .first_chain
        .and_then(|s| run.evals.iter().find(|e| e.env_steps == s))
        .map(|e| e.wall_seconds);
    let summary = Summary {
        chain_success: run.final_run.chain_success,
        env_steps: run.env_steps,
        env_steps_to_first_chain: run.first_chain,
        wall_seconds_to_first_chain: first_wall,
        wall_seconds: run.wall_seconds,
        env_steps_per_second: run.env_steps as f64 / run.wall_seconds.max(1e-9),
        skills_reached: run.final_run.skills_reached,
        skills_total: n,
        max_zone: run.final_run.max_zone,
        policy_from_step: run.policy_from_step,
        seed: job.dcil.seed,
        demo: match &job.demo {
            DemoSource::Rrt(s) => format!("rrt:{s}"),
            DemoSource::File(p) => p.display().to_string(),
        },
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

/// Refuses an existing non-empty run directory unless `force` (checked before a run starts, so
/// a long run does not end in this error).
pub fn check_out_dir(out: &Path, force: bool) -> Result<(), String> {
    if out.exists() {
        let empty = out
            .read_dir()
            .map(|mut d| d.next().is_none())
            .unwrap_or(false);
        if !empty && !force {
            return Err(format!(
                "{} exists and is not empty (use --force to replace it)",
                out.display()
            ));
        }
    }
    Ok(())
}

/// Writes a run directory atomically: everything goes to a sibling temporary directory that is
/// renamed into place at the end, so a directory named `out` is always complete.
pub fn write_run_dir(
    out: &Path,
    settings: &crate::settings::Settings,
    job: &Job,
    o: &Outcome,
    force: bool,
) -> Result<(), String> {
    check_out_dir(out, force)?;
    let name = out.file_name().and_then(|n| n.to_str()).unwrap_or("run");
    let tmp = out.with_file_name(format!(".{name}.partial-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).map_err(|e| format!("{}: {e}", tmp.display()))?;
    let w = |file: &str, bytes: &[u8]| {
        std::fs::write(tmp.join(file), bytes)
            .map_err(|e| format!("{}: {e}", tmp.join(file).display()))
    };
    w("policy.dcil", &o.blob)?;
    w("demo.csv", o.demo.to_csv().as_bytes())?;
    let mut csv = String::from(
        "env_steps,wall_seconds,skills_reached,skills_total,max_zone,chain_success,train_success_rate,critic_loss,mean_q,alpha\n",
    );
    for e in &o.evals {
        let u = &e.last_update;
        let _ = writeln!(
            csv,
            "{},{:.3},{},{},{},{},{:.4},{:.5},{:.4},{:.4}",
            e.env_steps,
            e.wall_seconds,
            e.skills_reached,
            o.summary.skills_total,
            e.max_zone,
            e.chain_success as u8,
            e.train_success_rate,
            u.critic_loss,
            u.mean_q,
            u.alpha
        );
    }
    w("metrics.csv", csv.as_bytes())?;
    w("config.toml", settings.to_toml().as_bytes())?;
    w("config.txt", format!("{job:#?}\n").as_bytes())?;
    crate::plot::run_plots(&tmp, o)?;
    let mut s = o.summary.clone();
    s.out = Some(out.display().to_string());
    w(
        "summary.json",
        serde_json::to_string_pretty(&s)
            .unwrap_or_default()
            .as_bytes(),
    )?;
    if out.exists() {
        std::fs::remove_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    }
    if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|e| format!("{}: {e}", parent.display()))?;
    }
    std::fs::rename(&tmp, out).map_err(|e| format!("{}: {e}", out.display()))?;
    tracing::info!(dir = %out.display(), "run directory written");
    Ok(())
}
