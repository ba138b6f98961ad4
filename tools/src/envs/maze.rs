//! The Dubins maze in the tool: RRT demonstrations (or a CSV, JSON or `.npy` file), DCIL and
//! the paper's baselines, `demo.csv`, the maze figure, the animation and the learning curves.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use dcil_maze::env::DubinsMaze;
use dcil_maze::policy::{self, STATE, STATE_NAMES};
use dcil_train::baselines::{self, BaselineRun, DemoPairs, Method};
use dcil_train::config::{EnvName, TrainConfig};
use dcil_train::demo::Demo;
use dcil_train::skills::{self, Skills};

use super::{Environment, Prepared, RunData};
use crate::job::{
    self, Control, Ended, Int8Summary, Outcome, Paused, Summary, TrainEnd, demo_name,
};
use crate::plot::CurvePoint;

/// The maze.
#[derive(Debug, Clone, Copy)]
pub struct Maze;

impl Environment for Maze {
    fn name(&self) -> EnvName {
        EnvName::MAZE
    }

    fn figure_files(&self) -> &'static [&'static str] {
        &[
            "maze.png",
            "maze.svg",
            "chain.gif",
            "learning.png",
            "learning.svg",
        ]
    }

    fn defaults(&self) -> TrainConfig {
        TrainConfig::default()
    }

    fn default_out(&self) -> &'static str {
        "runs/latest"
    }

    fn dims(&self) -> (usize, usize, usize) {
        (STATE, policy::GOAL, policy::ACTION)
    }

    fn zones(&self) -> bool {
        true
    }

    fn runs_baselines(&self) -> bool {
        true
    }

    fn generated_name(&self, c: &TrainConfig) -> String {
        let e = &c.env;
        if e.demo_clearance == dcil_train::config::DEFAULT_CLEARANCE {
            format!("rrt:{}", e.demo_seed)
        } else {
            format!("rrt:{}@{}", e.demo_seed, e.demo_clearance)
        }
    }

    fn policy_shape(&self) -> (usize, usize, [usize; 2], usize) {
        (STATE, policy::GOAL, policy::HIDDEN, policy::ACTION)
    }

    simulated_blob_methods!(
        policy,
        DubinsMaze::new,
        Some(dcil_maze::dynamics::LAST_ZONE)
    );

    fn prepare(&self, c: &TrainConfig) -> Result<Box<dyn Prepared>, String> {
        let demo = load_demo(c)?;
        let cut = skills::extract_turning(
            &demo,
            &policy::goal_space(),
            &c.skills,
            Some(policy::HEADING),
        )
        .map_err(|e| format!("{}: {e}", demo_name(c)))?;
        let skills = cut
            .skills(&demo.states)
            .map_err(|e| format!("{}: skill table: {e}", demo_name(c)))?;
        Ok(Box::new(MazeJob { demo, skills }))
    }
}

/// The demonstration a configuration names, with errors that name the file.
pub fn load_demo(c: &TrainConfig) -> Result<Demo<STATE>, String> {
    let e = &c.env;
    let mut d = match &e.demo {
        Some(p) => {
            let d = dcil_train::demo::load(p, &policy::STATE_NAMES).map_err(|e| e.to_string())?;
            dcil_maze::env::check_demo(&d).map_err(|e| format!("{}: {e}", p.display()))?;
            d
        }
        None => {
            let rrt = dcil_maze::rrt::RrtConfig {
                clearance: e.demo_clearance,
                ..Default::default()
            };
            dcil_maze::rrt::demo(e.demo_seed, &rrt).map_err(|e| e.to_string())?
        }
    };
    if e.demo_jitter > 0.0 || e.demo_smooth > 0 {
        d.states = dcil_maze::env::vary_demo(
            &d.states,
            e.demo_jitter,
            e.demo_smooth as usize,
            e.demo_seed,
        );
        dcil_maze::env::check_demo(&d).map_err(|err| {
            format!(
                "{} varied (env.demo_jitter {}, env.demo_smooth {}): {err}",
                demo_name(c),
                e.demo_jitter,
                e.demo_smooth
            )
        })?;
    }
    Ok(d)
}

/// A maze job's demonstration and skills.
#[derive(Debug)]
struct MazeJob {
    demo: Demo<STATE>,
    /// Its skills, with the demonstration's states inside each piece.
    skills: Skills<STATE, { policy::GOAL }, { policy::SKILLS }>,
}

impl Prepared for MazeJob {
    fn digest(&self) -> u64 {
        job::states_digest(&self.demo.states)
    }

    fn demo_file(&self, c: &TrainConfig, name: &str) -> (String, String) {
        let line = format!(
            "{name}: {} states, arc length {:.2}, {} skills at eps_dist {}",
            self.demo.states.len(),
            self.demo.arc_length(&policy::goal_space()),
            self.skills.table.len(),
            c.skills.eps_dist
        );
        (self.demo.to_csv(&STATE_NAMES), line)
    }

    fn run(self: Box<Self>, c: &TrainConfig, ctl: Control<'_>) -> Result<Ended, String> {
        let MazeJob { demo, skills } = *self;
        if c.method != Method::Dcil {
            let run = match baseline_in(c, &demo, ctl)? {
                Paused::Done(run) => run,
                Paused::Stopped(at) => return Ok(Ended::Stopped(at)),
            };
            return Ok(Ended::Done(Box::new(Outcome {
                summary: summarize_baseline(c, &run),
                evals: run.evals,
                blob: Vec::new(),
                int8_blob: Vec::new(),
                data: Box::new(MazeRun(demo)),
            })));
        }
        let mut env = DubinsMaze::new();
        let t = match job::train_in(c, &mut env, &skills, demo.states.len(), ctl)? {
            TrainEnd::Trained(t) => t,
            TrainEnd::Stopped(at) => return Ok(Ended::Stopped(at)),
        };
        let mut summary = job::summarize(c, &t.run, skills.table.len(), None);
        summary.int8 = Some(Int8Summary::of(&t));
        Ok(Ended::Done(Box::new(Outcome {
            summary,
            evals: t.run.evals,
            blob: t.blob,
            int8_blob: t.int8_blob,
            data: Box::new(MazeRun(demo)),
        })))
    }
}

/// A finished maze run's demonstration.
#[derive(Debug)]
struct MazeRun(Demo<STATE>);

impl RunData for MazeRun {
    fn demo_file(&self) -> (&'static str, String) {
        ("demo.csv", self.0.to_csv(&STATE_NAMES))
    }

    fn figures(
        &self,
        dir: &Path,
        blob: &[u8],
        curve: &[CurvePoint],
        summary: &Summary,
        title: &str,
        stop: &AtomicBool,
    ) -> Result<Vec<PathBuf>, String> {
        if blob.is_empty() {
            crate::figures::write_baseline_figures(dir, curve, summary.method, title)
        } else {
            crate::figures::write_run_figures(
                dir,
                blob,
                &self.0,
                curve,
                summary.skills_total,
                title,
                stop,
            )
        }
    }
}

/// A baseline of Figure 6 on the maze, with checkpoints, resume and a stop request (BC takes
/// no env step and seconds: it keeps no checkpoint).
fn baseline_in(
    c: &TrainConfig,
    demo: &Demo<STATE>,
    mut ctl: Control<'_>,
) -> Result<Paused<BaselineRun>, String> {
    tracing::info!(
        demo = demo_name(c),
        states = demo.states.len(),
        seed = c.seed,
        method = c.method.name(),
        max_steps = c.dcil.max_steps,
        resumed = ctl.resume.is_some(),
        "training a baseline"
    );
    let mut env = DubinsMaze::new();
    let actions = dcil_maze::env::demo_actions(&demo.states);
    let pairs = DemoPairs {
        states: &demo.states,
        actions: &actions,
    };
    if c.method == Method::Bc {
        if ctl.resume.is_some() {
            return Err("a bc run keeps no checkpoint to resume: start it again".into());
        }
        let mut failed = None;
        let run = baselines::bc::train(&mut env, &pairs, c, |p| {
            if let Err(e) = (ctl.on_eval)(p, 1) {
                failed = Some(e);
            }
            true
        });
        return failed.map_or(Ok(Paused::Done(run)), Err);
    }
    let trainer = match &ctl.resume {
        Some(bytes) => baselines::Resumable::resume(bytes, c, demo.states.len())
            .map_err(|e| format!("--resume: {e}"))?,
        None => baselines::Resumable::new(&env, &pairs, c)
            .ok_or_else(|| format!("{} is not a baseline", c.method.name()))?,
    };
    let mut job = baselines::Job {
        trainer,
        env,
        pairs,
        goal: std::marker::PhantomData::<[f32; policy::GOAL]>,
    };
    Ok(match job::drive(&mut job, &mut ctl, 1)? {
        Paused::Done(()) => Paused::Done(job.trainer.finish()),
        Paused::Stopped(at) => Paused::Stopped(at),
    })
}

/// The summary of a finished baseline run: its one goal is the demonstration's end.
fn summarize_baseline(c: &TrainConfig, run: &BaselineRun) -> Summary {
    let last = run.evals.last();
    let done = last.is_some_and(|e| e.chain_success);
    let first_wall = run
        .first_success
        .and_then(|s| run.evals.iter().find(|e| e.env_steps == s))
        .map(|e| e.wall_seconds);
    Summary {
        record: crate::record::RECORD_VERSION,
        chain_success: done,
        chain_strict: done,
        env_steps: run.env_steps,
        env_steps_to_first_chain: run.first_success,
        wall_seconds_to_first_chain: first_wall,
        env_steps_to_first_strict_chain: run.first_success,
        wall_seconds: run.wall_seconds,
        env_steps_per_second: run.env_steps as f64 / run.wall_seconds.max(1e-9),
        skills_reached: last.map_or(0, |e| e.skills_reached),
        skills_total: 1,
        max_zone: run.final_zone(),
        box_placed: None,
        policy_from_step: run.env_steps,
        wall_seconds_to_policy: None,
        robust_stop: None,
        seed: c.seed,
        demo: demo_name(c),
        variant: c.ablation.variant(),
        method: c.method,
        divergences: u32::from(run.diverged),
        diverged: run.diverged,
        int8: None,
        robustness: None,
        out: None,
    }
}
