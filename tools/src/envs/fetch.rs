//! The Fetch task in the tool (cargo feature `fetch`): its demonstrations (the scripted
//! expert's, or a `dcil-fetch-demo` JSON file), DCIL on MuJoCo, `demo.json` and its figures.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use dcil_core::GoalSpace;
use dcil_core::format::MetaView;
use dcil_fetch::env::{FetchDemo, FetchEnv, expert_demo, settle};
use dcil_fetch::layout::{self, FetchGoal, GOAL, STATE};
use dcil_fetch::policy::SKILLS;
use dcil_fetch::sim::{FetchSim, assets_dir};
use dcil_train::config::{EnvName, TrainConfig};
use dcil_train::skills::{self, Skills};

use super::{Environment, Prepared as PreparedJob, RunData};
use crate::blob::BlobAt;
use crate::job::{self, Control, Ended, Outcome, Summary, TrainEnd};
use crate::plot::{self, CurvePoint};

/// `$body` with `$p` the device policy module and `$space` the goal space of a blob whose
/// goal has `$goal` values: the fingers' ([`layout::FINGERS_GOAL`]) or the paper's (any other
/// length, which the paper's loader then refuses by name).
macro_rules! by_goal {
    ($goal:expr, $p:ident, $space:ident => $body:expr) => {
        if $goal == layout::FINGERS_GOAL {
            use dcil_fetch::policy::fingers as $p;
            let $space = layout::fingers_goal_space();
            $body
        } else {
            use dcil_fetch::policy as $p;
            let $space = layout::goal_space();
            $body
        }
    };
}

/// The goal length a blob declares (0 for bytes that are no blob: its loader says why).
fn goal_len(bytes: &[u8]) -> usize {
    dcil_core::format::BlobView::parse(bytes).map_or(0, |v| usize::from(v.meta().arch.goal))
}

/// The Fetch task.
#[derive(Debug, Clone, Copy)]
pub struct Fetch;

impl Environment for Fetch {
    fn name(&self) -> EnvName {
        dcil_fetch::NAME
    }

    fn figure_files(&self) -> &'static [&'static str] {
        &[
            "fetch.png",
            "fetch.svg",
            "skills.png",
            "skills.svg",
            "learning.png",
            "learning.svg",
        ]
    }

    fn defaults(&self) -> TrainConfig {
        dcil_fetch::env::train_config()
    }

    fn default_out(&self) -> &'static str {
        "runs/latest-fetch"
    }

    fn dims(&self) -> (usize, usize, usize) {
        (layout::STATE, layout::GOAL, layout::ACTION)
    }

    fn zones(&self) -> bool {
        false
    }

    fn runs_baselines(&self) -> bool {
        false
    }

    fn goal_spaces(&self) -> &'static [&'static str] {
        &FetchGoal::NAMES
    }

    fn accepts_shape(&self, shape: (usize, usize, [usize; 2], usize)) -> bool {
        use dcil_fetch::policy as p;
        let (s, g, h, a) = shape;
        (s, h, a) == (p::STATE, p::HIDDEN, p::ACTION) && (g == p::GOAL || g == p::fingers::GOAL)
    }

    fn generated_name(&self, c: &TrainConfig) -> String {
        format!("expert:{}", c.env.demo_seed)
    }

    fn policy_shape(&self) -> (usize, usize, [usize; 2], usize) {
        use dcil_fetch::policy as p;
        (p::STATE, p::GOAL, p::HIDDEN, p::ACTION)
    }

    fn load_check(&self, bytes: &[u8]) -> Result<(), String> {
        by_goal!(goal_len(bytes), fetch, _space => {
            let mut p = Box::new(fetch::Params::ZERO);
            fetch::load_into(bytes, &mut p)
                .map(|_| ())
                .map_err(|e| e.to_string())
        })
    }

    fn robustness_noise(&self) -> Option<crate::blob::Noise> {
        Some(dcil_fetch::env::ROBUSTNESS)
    }

    fn start_perturbation(&self) -> Option<&'static str> {
        Some(dcil_fetch::env::START_PERTURBATION)
    }

    fn chain(&self, bytes: &[u8], at: &BlobAt<'_>) -> Result<crate::blob::ExactChain, String> {
        by_goal!(goal_len(bytes), fetch, space => {
            let mut p = Box::new(fetch::Params::ZERO);
            let l = fetch::load_into(bytes, &mut p).map_err(|e| e.to_string())?;
            let demo = demo_for(at, &[&l.skills])?;
            let mut env =
                FetchEnv::with_goal_space(sim()?, &demo, space).map_err(|e| e.to_string())?;
            Ok(crate::blob::chain_loaded(&mut env, &l, None))
        })
    }

    fn noisy_chains(
        &self,
        blobs: &[&[u8]],
        at: &BlobAt<'_>,
        noise: crate::blob::Noise,
        norm_floor: f32,
        rule: dcil_core::TimeoutRule,
    ) -> Result<Vec<crate::blob::NoisyChains>, String> {
        // Blobs of one goal space at a time: those given together are one run's forms.
        let goal = blobs.first().map_or(GOAL, |b| goal_len(b));
        by_goal!(goal, fetch, space => {
            let mut params: Vec<Box<fetch::Params>> = blobs
                .iter()
                .map(|_| Box::new(fetch::Params::ZERO))
                .collect();
            let loaded = blobs
                .iter()
                .zip(&mut params)
                .map(|(b, p)| fetch::load_into(b, p).map_err(|e| e.to_string()))
                .collect::<Result<Vec<_>, _>>()?;
            // One demonstration and one scene for every blob.
            let skills: Vec<_> = loaded.iter().map(|l| &l.skills).collect();
            let demo = demo_for(at, &skills)?;
            let base = sim()?;
            loaded
                .iter()
                .map(|l| {
                    crate::blob::noisy_loaded(
                        || {
                            FetchEnv::with_goal_space(base.clone(), &demo, space)
                                .map_err(|e| e.to_string())
                        },
                        l,
                        noise,
                        norm_floor,
                        rule,
                    )
                })
                .collect()
        })
    }

    fn quantize(
        &self,
        dir: &Path,
        bytes: &[u8],
        flat: &[f32],
        meta: &MetaView<'_>,
    ) -> Result<(Vec<u8>, crate::quantize::Report), String> {
        let demo =
            FetchDemo::load(&dir.join("demo.json"), &mut sim()?).map_err(|e| e.to_string())?;
        by_goal!(goal_len(bytes), fetch, space => {
            let mut p = Box::new(fetch::Params::ZERO);
            let l = fetch::load_into(bytes, &mut p).map_err(|e| e.to_string())?;
            let mut env =
                FetchEnv::with_goal_space(sim()?, &demo, space).map_err(|e| e.to_string())?;
            crate::quantize::quantize_loaded(&mut env, &l, flat, meta, |b| {
                let mut q = Box::new(fetch::Params::ZERO);
                let l = fetch::load_into(b, &mut q).map_err(|e| e.to_string())?;
                let mut env =
                    FetchEnv::with_goal_space(sim()?, &demo, space).map_err(|e| e.to_string())?;
                Ok(dcil_train::chain_eval::run_loaded(&mut env, &l))
            })
        })
    }

    /// The skills are cut in the paper's goal space whatever `env.goal` says, so that the
    /// fingers' goal trains the same pieces, starts and budgets, each goal seen in its space.
    fn prepare(&self, c: &TrainConfig) -> Result<Box<dyn PreparedJob>, String> {
        let demo = load_demo(c)?;
        let states = demo.demo();
        let cut = skills::extract(&states, &layout::goal_space(), &c.skills)
            .map_err(|e| format!("{}: {e}", job::demo_name(c)))?;
        let gripper_goals = cut.skills.iter().map(|s| s.goal).collect();
        let goal = FetchGoal::named(c.env.goal.as_deref()).ok_or_else(|| {
            format!(
                "env.goal {:?}: Fetch's goal spaces are {}",
                c.env.goal,
                FetchGoal::NAMES.join(", ")
            )
        })?;
        fn with<const G: usize>(
            c: &TrainConfig,
            demo: FetchDemo,
            cut: &skills::Cut<STATE, G>,
            space: GoalSpace<STATE, G>,
            gripper_goals: Vec<[f32; GOAL]>,
        ) -> Result<Box<dyn PreparedJob>, String> {
            let skills = cut
                .skills(&demo.states)
                .map_err(|e| format!("{}: skill table: {e}", job::demo_name(c)))?;
            Ok(Box::new(Prepared {
                demo,
                skills,
                space,
                gripper_goals,
            }))
        }
        match goal {
            FetchGoal::Gripper => with(c, demo, &cut, layout::goal_space(), gripper_goals),
            FetchGoal::Fingers => {
                let space = layout::fingers_goal_space();
                let seen = cut
                    .in_goal_space(&space, &states.states)
                    .map_err(|e| format!("{}: {e}", job::demo_name(c)))?;
                with(c, demo, &seen, space, gripper_goals)
            }
        }
    }
}

/// A Fetch job's demonstration and skills, with goals of `G` values.
#[derive(Debug)]
struct Prepared<const G: usize> {
    /// The demonstration (observations and simulator states).
    pub demo: FetchDemo,
    /// Its skills, with the demonstration's states inside each piece.
    pub skills: Skills<STATE, G, SKILLS>,
    /// The goal space the skills' goals are in.
    pub space: GoalSpace<STATE, G>,
    /// The skills' goals in the paper's space, for the figures.
    pub gripper_goals: Vec<[f32; GOAL]>,
}

/// A finished Fetch run's data for its files and figures.
#[derive(Debug)]
pub struct FetchRun {
    /// The demonstration.
    pub demo: FetchDemo,
    /// The skills' goals in the paper's space (the gripper's place and the grasped flag).
    pub goals: Vec<[f32; GOAL]>,
    /// The final chained run's states.
    pub chain: Vec<[f32; STATE]>,
    /// Each skill alone from its start with the final policy.
    pub alone: Vec<dcil_train::chain_eval::SkillAlone>,
}

/// The demonstration whose simulator states Fetch blobs' skills (`tables`) start from: the one
/// their caller trained them on, their run's `demo.json`, or the one the settings beside them
/// name (a run's `config.toml`, the committed policy's `policy.toml`). Refused unless it holds
/// every skill's start.
fn demo_for<const G: usize>(
    at: &BlobAt<'_>,
    tables: &[&dcil_core::SkillTable<STATE, G, SKILLS>],
) -> Result<FetchDemo, String> {
    let demo = match (at.config, at.dir) {
        (Some(c), _) => load_demo(c)?,
        (None, Some(dir)) => {
            let json = dir.join("demo.json");
            let settings = ["config.toml", "policy.toml"]
                .map(|f| dir.join(f))
                .into_iter()
                .find(|p| p.is_file());
            if json.is_file() {
                FetchDemo::load(&json, &mut sim()?).map_err(|e| e.to_string())?
            } else if let Some(p) = settings {
                load_demo(&crate::config_file::read_over(
                    &p,
                    &dcil_fetch::env::train_config(),
                )?)?
            } else {
                return Err(format!(
                    "a Fetch policy chains from its demonstration's simulator states: no demo.json, config.toml or policy.toml beside it in `{}`",
                    dir.display()
                ));
            }
        }
        (None, None) => return Err("a Fetch policy needs its demonstration".to_owned()),
    };
    let have: std::collections::HashSet<[u32; STATE]> =
        demo.states.iter().map(|s| s.map(f32::to_bits)).collect();
    match tables.iter().find_map(|t| {
        t.skills()
            .iter()
            .position(|s| !have.contains(&s.start.map(f32::to_bits)))
    }) {
        Some(k) => Err(format!(
            "the demonstration beside the policy is not the one it was trained on (skill {k}'s start is not one of its states)"
        )),
        None => Ok(demo),
    }
}

fn sim() -> Result<FetchSim, String> {
    FetchSim::load(&assets_dir().map_err(|e| e.to_string())?).map_err(|e| e.to_string())
}

/// The demonstration a configuration names: a file, or the expert's with `env.demo_seed`.
pub fn load_demo(c: &TrainConfig) -> Result<FetchDemo, String> {
    match &c.env.demo {
        Some(p) => FetchDemo::load(p, &mut sim()?).map_err(|e| e.to_string()),
        None => expert_demo(c.env.demo_seed).map_err(|e| e.to_string()),
    }
}

impl<const G: usize> PreparedJob for Prepared<G> {
    fn digest(&self) -> u64 {
        job::states_digest(&self.demo.states)
    }

    fn demo_file(&self, c: &TrainConfig, name: &str) -> (String, String) {
        let placed = sim()
            .ok()
            .zip(self.demo.sims.last())
            .is_some_and(|(mut s, last)| s.restore(last).is_ok() && settle(&mut s).placed());
        let line = format!(
            "{name}: {} states, the box {} at rest in the target compartment at the end, {} skills at eps_dist {}",
            self.demo.states.len(),
            if placed { "in" } else { "not in" },
            self.skills.table.len(),
            c.skills.eps_dist
        );
        (self.demo.to_json(), line)
    }

    fn run(self: Box<Self>, c: &TrainConfig, ctl: Control<'_>) -> Result<Ended, String> {
        run_with(c, *self, ctl)
    }
}

/// Trains a prepared Fetch job.
fn run_with<const G: usize>(
    c: &TrainConfig,
    p: Prepared<G>,
    ctl: Control<'_>,
) -> Result<Ended, String> {
    let Prepared {
        demo,
        skills,
        space,
        gripper_goals,
    } = p;
    let mut env = FetchEnv::with_goal_space(sim()?, &demo, space).map_err(|e| e.to_string())?;
    let mut t = match job::train_in(c, &mut env, &skills, demo.states.len(), ctl)? {
        TrainEnd::Trained(t) => t,
        TrainEnd::Stopped(at) => return Ok(Ended::Stopped(at)),
    };
    let codec = dcil_train::codec::InputCodec {
        space,
        encoding: c.dcil.goal_encoding,
    };
    let alone = dcil_train::chain_eval::each_skill_alone(
        &mut env,
        &skills.table,
        &codec,
        &mut t.run.sac,
        &t.run.norm,
    );
    if env.misses() > 0 {
        return Err(format!(
            "internal: {} resets to states the demonstration does not have",
            env.misses()
        ));
    }
    // The task as the chain's end is judged (the box at rest in the compartment after the
    // settle time), not the box's place at the last tick.
    let placed = t.run.final_run.task_done;
    let mut summary = job::summarize(c, &t.run, skills.table.len(), Some(placed));
    summary.int8 = Some(job::Int8Summary::of(&t));
    let goals = gripper_goals;
    Ok(Ended::Done(Box::new(Outcome {
        summary,
        blob: t.blob,
        int8_blob: t.int8_blob,
        data: Box::new(FetchRun {
            demo,
            goals,
            chain: t.run.final_run.states,
            alone,
        }),
        evals: t.run.evals,
    })))
}

/// Each skill alone, for its figure.
pub fn skills_scene(r: &FetchRun, title: &str) -> crate::plot::SkillsScene {
    crate::plot::SkillsScene {
        distance: r.alone.iter().map(|a| a.distance).collect(),
        reached: r.alone.iter().map(|a| a.reached).collect(),
        flags_match: r.alone.iter().map(|a| a.flags_match).collect(),
        radius: layout::SUCCESS_RADIUS,
        title: title.to_owned(),
    }
}

/// The paths of a run for its figure: the gripper's and the box's, demonstrated and chained.
pub fn scene(r: &FetchRun, title: &str) -> crate::plot::FetchScene {
    let xyz = |s: &[f32; STATE], at: usize| [s[at], s[at + 1], s[at + 2]];
    crate::plot::FetchScene {
        demo_gripper: r
            .demo
            .states
            .iter()
            .map(|s| xyz(s, layout::GRIPPER_POS))
            .collect(),
        demo_box: r
            .demo
            .states
            .iter()
            .map(|s| xyz(s, layout::OBJECT_POS))
            .collect(),
        run_gripper: r
            .chain
            .iter()
            .map(|s| xyz(s, layout::GRIPPER_POS))
            .collect(),
        run_box: r.chain.iter().map(|s| xyz(s, layout::OBJECT_POS)).collect(),
        goals: r.goals.clone(),
        compartment: (
            dcil_fetch::expert::TARGET_CENTRE.map(|v| v as f32),
            dcil_fetch::expert::TARGET_HALF.map(|v| 0.9 * v as f32),
        ),
        title: title.to_owned(),
    }
}

impl RunData for FetchRun {
    fn demo_file(&self) -> (&'static str, String) {
        ("demo.json", self.demo.to_json())
    }

    fn figures(
        &self,
        dir: &Path,
        _blob: &[u8],
        curve: &[CurvePoint],
        summary: &Summary,
        title: &str,
        _stop: &AtomicBool,
    ) -> Result<Vec<PathBuf>, String> {
        let mut written = plot::fetch_figure(&dir.join("fetch"), &scene(self, title))?;
        written.extend(plot::skills_figure(
            &dir.join("skills"),
            &skills_scene(self, &format!("{title}: each skill alone, final policy")),
        )?);
        // No zones on Fetch.
        let curves = plot::learning_curves(curve, summary.skills_total, None, title.to_owned());
        written.extend(plot::panels_figure(&dir.join("learning"), &curves)?);
        Ok(written)
    }
}
