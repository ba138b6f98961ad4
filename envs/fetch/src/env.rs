//! The Fetch task as the trainer's environment, and its demonstration files.
//!
//! DCIL resets to demonstration states. A maze state is the whole simulator state; a Fetch
//! observation is not (MuJoCo also keeps velocities of every dof, the controls, the solver's warm
//! start…), so a Fetch demonstration carries, beside each observation, the [`SimState`] it was
//! read from, and [`FetchEnv`] resets to an observation through that saved state.

use std::collections::HashMap;
use std::path::Path;

use dcil_core::{ActionBounds, GoalSpace};
use dcil_train::demo::{Demo, DemoError, DemoErrorKind, MIN_STATES};
use dcil_train::env::GoalEnv;
use serde::{Deserialize, Serialize};

use crate::layout::{self, ACTION, GOAL, STATE};
use crate::policy;
use crate::sim::{FetchError, FetchSim, Perturbation, SimState};

/// A Fetch demonstration: the observation and the simulator state of every control period.
#[derive(Debug, Clone, PartialEq)]
pub struct FetchDemo {
    /// The observations, in time order.
    pub states: Vec<[f32; STATE]>,
    /// `sims[i]`: the simulator state `states[i]` was observed in.
    pub sims: Vec<SimState>,
}

/// The file's name for its kind.
const KIND: &str = "dcil-fetch-demo";
/// The file format's version.
const VERSION: u32 = 1;

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    kind: String,
    version: u32,
    /// How the simulator states were saved (MuJoCo's state signature).
    mujoco: String,
    states: Vec<Vec<f32>>,
    sim_states: Vec<Vec<f64>>,
}

fn bad(path: &Path, line: Option<usize>, kind: DemoErrorKind) -> DemoError {
    DemoError {
        path: path.to_path_buf(),
        line,
        kind,
    }
}

impl FetchDemo {
    /// The state-only demonstration the skills are cut from.
    pub fn demo(&self) -> Demo<STATE> {
        Demo {
            states: self.states.clone(),
        }
    }

    /// The demonstration as its JSON file; every value reads back to the same bits.
    pub fn to_json(&self) -> String {
        let file = File {
            kind: KIND.to_owned(),
            version: VERSION,
            mujoco: crate::sim::STATE_SIGNATURE.to_owned(),
            states: self.states.iter().map(|s| s.to_vec()).collect(),
            sim_states: self.sims.iter().map(|s| s.0.clone()).collect(),
        };
        serde_json::to_string(&file).unwrap_or_default()
    }

    /// Reads a demonstration file, checking it against `sim`: every observation must be what
    /// its simulator state shows (so a reset puts the robot where the demonstration was).
    pub fn load(path: &Path, sim: &mut FetchSim) -> Result<Self, DemoError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| bad(path, None, DemoErrorKind::Io(e.to_string())))?;
        Self::parse(&text, path, sim)
    }

    /// [`FetchDemo::load`] from the file's text.
    pub fn parse(text: &str, path: &Path, sim: &mut FetchSim) -> Result<Self, DemoError> {
        let file: File = serde_json::from_str(text)
            .map_err(|e| bad(path, Some(e.line()), DemoErrorKind::Json(e.to_string())))?;
        let invalid = |why: String| bad(path, None, DemoErrorKind::Invalid(why));
        if file.kind != KIND || file.version != VERSION {
            return Err(invalid(format!(
                "a {} v{} file, expected {KIND} v{VERSION}",
                file.kind, file.version
            )));
        }
        if file.mujoco != crate::sim::STATE_SIGNATURE {
            return Err(invalid(format!(
                "simulator states saved as {}, this build saves {}",
                file.mujoco,
                crate::sim::STATE_SIGNATURE
            )));
        }
        if file.states.len() < MIN_STATES {
            return Err(bad(
                path,
                None,
                DemoErrorKind::TooFewStates {
                    found: file.states.len(),
                    min: MIN_STATES,
                },
            ));
        }
        if file.sim_states.len() != file.states.len() {
            return Err(invalid(format!(
                "{} observations but {} simulator states",
                file.states.len(),
                file.sim_states.len()
            )));
        }
        let size = sim.state_size();
        let mut demo = FetchDemo {
            states: Vec::with_capacity(file.states.len()),
            sims: Vec::with_capacity(file.states.len()),
        };
        for (i, (s, q)) in file.states.iter().zip(&file.sim_states).enumerate() {
            let at = |kind| bad(path, None, kind);
            let state: [f32; STATE] = s.as_slice().try_into().map_err(|_| {
                at(DemoErrorKind::WrongDimension {
                    expected: STATE,
                    found: s.len(),
                })
            })?;
            if q.len() != size {
                return Err(invalid(format!(
                    "state {i}: a simulator state of {} values, the scene has {size}",
                    q.len()
                )));
            }
            if !state.iter().all(|v| v.is_finite()) || !q.iter().all(|v| v.is_finite()) {
                return Err(at(DemoErrorKind::NonFinite));
            }
            let saved = SimState(q.clone());
            sim.restore(&saved)
                .map_err(|e| invalid(format!("state {i}: {e}")))?;
            if bits(&sim.observe()) != bits(&state) {
                return Err(invalid(format!(
                    "state {i}: the observation is not what its simulator state shows"
                )));
            }
            demo.states.push(state);
            demo.sims.push(saved);
        }
        Ok(demo)
    }
}

fn bits(s: &[f32; STATE]) -> [u32; STATE] {
    s.map(f32::to_bits)
}

/// Records a demonstration by the scripted expert ([`crate::expert`]) with the variations of
/// `seed`, from the scene's start.
pub fn expert_demo(seed: u64) -> Result<FetchDemo, FetchError> {
    let mut sim = FetchSim::load(&crate::sim::assets_dir()?)?;
    let rec = crate::expert::demonstrate(&mut sim, seed)?;
    if !rec.placed {
        return Err(FetchError::Layout(format!(
            "the expert's demonstration {seed} did not place the box"
        )));
    }
    Ok(FetchDemo {
        states: rec.states,
        sims: rec.sims,
    })
}

/// The Fetch task for the trainer: resets go through the simulator states of the registered
/// demonstration. `G` is the goal's length: the paper's [`GOAL`] by default, or
/// [`layout::FINGERS_GOAL`] ([`FetchEnv::with_goal_space`]).
#[derive(Debug)]
pub struct FetchEnv<const G: usize = GOAL> {
    sim: FetchSim,
    state: [f32; STATE],
    resets: HashMap<[u32; STATE], SimState>,
    first: SimState,
    misses: u64,
    space: GoalSpace<STATE, G>,
    bounds: ActionBounds<ACTION>,
    /// What the last judgement of the task left ([`settle`]).
    settled: Option<Settled>,
}

impl FetchEnv {
    /// The scene, at the first state of `demo`, able to reset to any of its states, with the
    /// paper's goal.
    pub fn new(sim: FetchSim, demo: &FetchDemo) -> Result<Self, FetchError> {
        Self::with_goal_space(sim, demo, layout::goal_space())
    }
}

impl<const G: usize> FetchEnv<G> {
    /// [`FetchEnv::new`] with the goal space `space`.
    pub fn with_goal_space(
        mut sim: FetchSim,
        demo: &FetchDemo,
        space: GoalSpace<STATE, G>,
    ) -> Result<Self, FetchError> {
        let first = demo.sims.first().ok_or(FetchError::StateSize {
            expected: 1,
            found: 0,
        })?;
        sim.restore(first)?;
        let resets = demo
            .states
            .iter()
            .zip(&demo.sims)
            .map(|(s, q)| (bits(s), q.clone()))
            .collect();
        Ok(Self {
            state: sim.observe(),
            sim,
            resets,
            first: first.clone(),
            misses: 0,
            space,
            bounds: policy::action_bounds(),
            settled: None,
        })
    }

    /// Resets asked for a state that is not one of the demonstration's (each went to the
    /// demonstration's first state instead). DCIL only resets to skill starts, so this is 0.
    pub fn misses(&self) -> u64 {
        self.misses
    }

    /// The simulator.
    pub fn sim(&self) -> &FetchSim {
        &self.sim
    }
}

impl<const G: usize> GoalEnv<STATE, G, ACTION> for FetchEnv<G> {
    const POLICY_HIDDEN: [usize; 2] = policy::HIDDEN;

    fn goal_space(&self) -> &GoalSpace<STATE, G> {
        &self.space
    }
    fn action_bounds(&self) -> &ActionBounds<ACTION> {
        &self.bounds
    }
    fn reset_to(&mut self, state: &[f32; STATE]) {
        let saved = match self.resets.get(&bits(state)) {
            Some(q) => q,
            None => {
                self.misses += 1;
                &self.first
            }
        };
        // Every registered state was restored once when the demonstration was checked.
        let _ = self.sim.restore(saved);
        self.state = self.sim.observe();
    }
    fn step(&mut self, action: &[f32; ACTION]) {
        self.sim.step(action);
        self.state = self.sim.observe();
    }
    fn state(&self) -> &[f32; STATE] {
        &self.state
    }
    fn snapshot(&self) -> Vec<f64> {
        self.sim.save().0
    }
    fn restore(&mut self, snapshot: &[f64]) -> bool {
        let ok = self.sim.restore(&SimState(snapshot.to_vec())).is_ok();
        self.state = self.sim.observe();
        ok
    }
    fn start_perturbation(&self) -> Option<&'static str> {
        Some(START_PERTURBATION)
    }
    /// The box shifted by up to ±1 cm in x and y and turned by up to ±0.05 rad, each arm joint
    /// turned by up to ±0.01 rad, uniform, all times `scale`.
    fn perturb_start(&mut self, scale: f32, rng: &mut impl rand_core::Rng) -> bool {
        let mut u = |half: f64| {
            half * f64::from(scale) * f64::from(2.0 * dcil_train::rng::uniform_f32(rng) - 1.0)
        };
        let p = Perturbation {
            box_xy: [u(0.01), u(0.01)],
            box_yaw: u(0.05),
            arm: std::array::from_fn(|_| u(0.01)),
        };
        self.sim.perturb(&p);
        self.state = self.sim.observe();
        true
    }
    /// The contact flags and the grasped flag.
    fn exact_coordinate(&self, i: usize) -> bool {
        i >= layout::CONTACTS
    }
    /// The task: the box at rest in the target compartment once the controller has held its
    /// safe action for the settle time ([`settle`]).
    fn task_done_at_end(&mut self) -> bool {
        let settled = settle(&mut self.sim);
        self.state = self.sim.observe();
        self.settled = Some(settled);
        settled.placed()
    }
    fn task_report(&self) -> Option<String> {
        let seconds = SETTLE_TICKS as f64 * layout::PERIOD_US as f64 * 1e-6;
        self.settled
            .map(|s| format!("after {seconds} s of the safe action, {}", s.describe()))
    }
}

/// [`FetchEnv`]'s start perturbation at scale 1 (issue 32; the Fetch issue's robust goal).
pub const START_PERTURBATION: &str =
    "the box ±1 cm in x and y and ±0.05 rad in yaw, each arm joint ±0.01 rad, uniform";

/// What every `dcil train --env fetch` measures its exported policies under (f32 and int8, in
/// `summary.json`): the start perturbed at scale 1 ([`START_PERTURBATION`]) and ±0.01 error on
/// every action, 50 runs from noise seed 3,000,001. No sensor noise: the Fetch policies trained
/// so far read 1 mm on their static inputs as a 10σ move (`docs/robustness.md`).
pub const ROBUSTNESS: dcil_train::noise::Noise = dcil_train::noise::Noise {
    amp: 0.01,
    goal_sigma: 0.0,
    state_sigma: 0.0,
    start_perturb: 1.0,
    runs: 50,
    ..dcil_train::noise::Noise::ROBUSTNESS
};

/// Whether the box's centre is in the target compartment in `state` (at rest or not).
pub fn box_in_compartment(state: &[f32; STATE]) -> bool {
    let p = &state[layout::OBJECT_POS..layout::OBJECT_POS + 3];
    crate::expert::in_target([f64::from(p[0]), f64::from(p[1]), f64::from(p[2])])
}

/// Control ticks the controller holds its safe action after the chain has ended, before the
/// task is judged: 2 s.
pub const SETTLE_TICKS: usize = 50;
/// The box is at rest below this speed of its centre (m/s), over the settle time's last tick.
pub const REST_SPEED: f32 = 0.01;

/// What the settle time leaves ([`settle`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settled {
    /// The box's centre in the target compartment.
    pub in_compartment: bool,
    /// The box's speed over the last tick (m/s).
    pub speed: f32,
    /// A finger touching the box.
    pub touched: bool,
}

impl Settled {
    /// The task done: the box in the compartment, at rest, no finger touching it.
    pub fn placed(&self) -> bool {
        self.in_compartment && self.speed < REST_SPEED && !self.touched
    }

    /// In words: "the box in the compartment, at 0.000 m/s, untouched".
    pub fn describe(&self) -> String {
        format!(
            "the box {} the compartment, at {:.3} m/s, {}",
            if self.in_compartment { "in" } else { "out of" },
            self.speed,
            if self.touched {
                "a finger touching it"
            } else {
                "untouched"
            }
        )
    }
}

/// Holds the controller's safe action ([`crate::pil::SAFE_ACTION`]: zero torques, the fingers
/// at the middle of their range) for [`SETTLE_TICKS`] with the arm holding itself
/// ([`FetchSim::step_holding`]), and says where that leaves the box.
pub fn settle(sim: &mut FetchSim) -> Settled {
    use crate::pil::SAFE_ACTION;
    for _ in 1..SETTLE_TICKS {
        sim.step_holding(&SAFE_ACTION);
    }
    let before = sim.observe();
    sim.step_holding(&SAFE_ACTION);
    let after = sim.observe();
    let at = layout::OBJECT_POS;
    let speed = (0..3)
        .map(|k| (after[at + k] - before[at + k]).powi(2))
        .sum::<f32>()
        .sqrt()
        / (layout::PERIOD_US as f32 * 1e-6);
    Settled {
        in_compartment: box_in_compartment(&after),
        speed,
        touched: after[layout::CONTACTS] != 0.0 || after[layout::CONTACTS + 1] != 0.0,
    }
}

/// DCIL's settings for Fetch (docs/fetch.md gives the reasons): the authors' Fetch values where
/// they fit a 2-core machine, the maze's loop otherwise.
pub fn train_config() -> dcil_train::config::TrainConfig {
    let mut c = dcil_train::config::TrainConfig::default();
    c.env.name = crate::NAME;
    // Pieces of 0.3 m of gripper path (and a cut wherever the grasp flag changes); the
    // authors' budget of twice the piece's length; the paper's success radius.
    c.skills.eps_dist = 0.3;
    c.skills.beta = 2.0;
    c.skills.eps_success = layout::SUCCESS_RADIUS;
    c.sac.batch_size = 128;
    c.sac.critic_hidden = vec![128, 128];
    c.sac.gamma = 0.95;
    c.sac.learning_starts = 5_000;
    c.sac.buffer_size = 500_000;
    c.dcil.max_steps = 500_000;
    c.dcil.eval_every = 5_000;
    // The paper's exploration: the policy's own noise on every skill (the maze's wider noise on
    // unsolved skills is a maze measurement; docs/results.md).
    c.dcil.explore_unsolved = 1.0;
    // The paper's chaining bonus (the deficit form is a maze measurement).
    c.dcil.bonus = dcil_train::dcil::BonusForm::Paper;
    // Rollouts from the skills' demonstrated starts only (practice inside a piece is a maze
    // measurement too).
    (c.dcil.practice_resets, c.dcil.practice_unsolved) = (0.0, false);
    // A chain succeeds only by reaching every goal in order: with the maze's rule (go on after
    // a timeout) an arm can reach the last goal, the gripper's final place, without the box.
    c.dcil.eval_timeout = dcil_core::TimeoutRule::Stop;
    c.dcil.explore_double_after = 0;
    c.dcil.explore_links = false;
    // The int8 form calibrated on the exported chain's own states: calibrated on replay states
    // (early exploration's too) it lost the exact chain of a dev policy that does the task, and
    // a held-out one's a tick late (docs/results.md, 2026-12-24).
    c.dcil.int8_calibration = dcil_train::dcil::Int8Calibration::Chain;
    // Training for robustness (smoothness, perturbed starts, the robust stop rule) is a maze
    // measurement too (docs/robustness.md).
    c.without_robust_training()
}
