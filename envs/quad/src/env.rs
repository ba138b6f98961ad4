//! The quadrotor as the trainer's environment, its settings, and the check of a demonstration
//! file.

use dcil_core::{ActionBounds, GoalSpace};
use dcil_train::config::TrainConfig;
use dcil_train::env::GoalEnv;

use crate::dynamics;
use crate::policy::{self, ACTION, GOAL, STATE};

/// The quadrotor ([`crate::dynamics`]): state (x, z, θ, ẋ, ż, θ̇), goal (x, z), two rotor
/// commands in [−1, 1].
#[derive(Debug, Clone)]
pub struct Quad {
    state: [f32; STATE],
    space: GoalSpace<STATE, GOAL>,
    bounds: ActionBounds<ACTION>,
}

impl Default for Quad {
    fn default() -> Self {
        Self::new()
    }
}

impl Quad {
    /// A quadrotor hovering at the slalom's start.
    pub fn new() -> Self {
        Self {
            state: dynamics::START,
            space: policy::goal_space(),
            bounds: policy::action_bounds(),
        }
    }
}

impl GoalEnv<STATE, GOAL, ACTION> for Quad {
    const POLICY_HIDDEN: [usize; 2] = policy::HIDDEN;

    fn goal_space(&self) -> &GoalSpace<STATE, GOAL> {
        &self.space
    }
    fn action_bounds(&self) -> &ActionBounds<ACTION> {
        &self.bounds
    }
    fn reset_to(&mut self, state: &[f32; STATE]) {
        self.state = *state;
    }
    fn step(&mut self, action: &[f32; ACTION]) {
        Self::model_step(&mut self.state, action);
    }
    /// Its dynamics: the state is the whole simulator state.
    fn model_step(state: &mut [f32; STATE], action: &[f32; ACTION]) -> bool {
        dynamics::step(state, *action);
        true
    }
    fn state(&self) -> &[f32; STATE] {
        &self.state
    }
    fn zone(&self, state: &[f32; STATE]) -> Option<u8> {
        Some(dynamics::zone(state[0]))
    }
}

/// DCIL's settings for the quadrotor: the maze's method, with pieces and a success radius
/// fitted to a flight of about 7 m at 1 m/s sampled every 0.1 s (`docs/quad.md`).
pub fn train_config() -> TrainConfig {
    let mut c = TrainConfig::default();
    c.env.name = crate::NAME;
    c.skills.eps_dist = 0.8;
    c.skills.beta = 1.5;
    c.skills.eps_success = dynamics::SUCCESS_RADIUS;
    // A chain succeeds only by reaching every goal in order: with the maze's rule (go on after
    // a timeout) a flight can reach the finish past goals it missed.
    c.dcil.eval_timeout = dcil_core::TimeoutRule::Stop;
    // Training for robustness as the maze's defaults do it (the robust stop rule, smoothness,
    // perturbed starts): on the held-out runs 2-11 x 2-4, 71.1 % -> 98.8 % of noisy chains
    // strict (results/quad-robust).
    c
}

pub use dcil_train::demo::BadDemo;

/// Whether `v` is within ±`m` (never a NaN).
fn within(v: f32, m: f32) -> bool {
    (-m..=m).contains(&v)
}

/// Checks a demonstration against the world: every state outside the walls, tilt and rates
/// within the dynamics' limits.
pub fn check_demo(demo: &dcil_train::demo::Demo<STATE>) -> Result<(), BadDemo> {
    for (index, s) in demo.states.iter().enumerate() {
        let why = if dynamics::blocked(s[0], s[1]) {
            "outside the world (0, 6) × (0, 3) or in a gate's wall"
        } else if !within(s[2], dynamics::THETA_MAX) {
            "tilt beyond the attitude limit (±1 rad)"
        } else if !(within(s[3], dynamics::V_MAX) && within(s[4], dynamics::V_MAX)) {
            "speed beyond ±3 m/s"
        } else if !within(s[5], dynamics::OMEGA_MAX) {
            "tilt rate beyond ±6 rad/s"
        } else {
            continue;
        };
        return Err(BadDemo { index, why });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use dcil_train::demo::Demo;

    #[test]
    fn demonstrations_in_a_wall_or_beyond_the_limits_are_refused() {
        let ok = Demo {
            states: vec![dynamics::START, [0.6, 1.0, 0.1, 1.0, 0.0, 0.0]],
        };
        assert_eq!(check_demo(&ok), Ok(()));
        let wall = Demo {
            states: vec![dynamics::START, [1.5, 1.0, 0.0, 0.0, 0.0, 0.0]],
        };
        assert_eq!(check_demo(&wall).unwrap_err().index, 1);
        let tilted = Demo {
            states: vec![[0.6, 1.0, 1.2, 0.0, 0.0, 0.0]],
        };
        assert!(check_demo(&tilted).unwrap_err().why.contains("tilt"));
        let nan = Demo {
            states: vec![[0.6, 1.0, 0.0, f32::NAN, 0.0, 0.0]],
        };
        assert!(check_demo(&nan).unwrap_err().to_string().contains("row 1"));
    }
}
