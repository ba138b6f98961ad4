//! The quadrotor's deployed policy, named once: every user of the shape (firmware, tools,
//! tests, the trainer's actor widths) refers to these.

use dcil_core::format;
use dcil_core::{ActionBounds, GoalSpace};
use dcil_runtime::SensorLimits;

use crate::dynamics;

/// State (x, z, θ, ẋ, ż, θ̇).
pub const STATE: usize = 6;
/// Goal (x, z).
pub const GOAL: usize = 2;
/// The state's coordinates by name (CSV headers).
pub const STATE_NAMES: [&str; STATE] = ["x", "z", "theta", "vx", "vz", "omega"];
/// The actor's hidden widths on the device (and so in training).
pub const HIDDEN: [usize; 2] = [64, 64];
/// Two rotor commands.
pub const ACTION: usize = 2;
/// The controller's tick period in microseconds (0.1 s, [`dynamics::SUBSTEPS`] ·
/// [`dynamics::DT`]).
pub const PERIOD_US: u64 = 100_000;
/// Skill capacity of the device's table.
pub const SKILLS: usize = format::MAX_SKILLS;

dcil_runtime::device_policy!("quadrotor");

/// p_G: the body's (x, z).
pub fn goal_space() -> GoalSpace<STATE, GOAL> {
    GoalSpace::prefix()
}

/// Each rotor command in [−1, 1] (0 is half the most thrust: level hover).
pub const fn action_bounds() -> ActionBounds<ACTION> {
    ActionBounds::UNIT
}

/// The range a real quadrotor's state can take: inside the world, tilt and rates within the
/// dynamics' limits with a margin for sensor noise.
pub const fn sensor_limits() -> SensorLimits<STATE> {
    let v = 1.5 * dynamics::V_MAX;
    let w = 1.5 * dynamics::OMEGA_MAX;
    SensorLimits {
        low: [0.0, 0.0, -1.5 * dynamics::THETA_MAX, -v, -v, -w],
        high: [
            dynamics::WIDTH,
            dynamics::HEIGHT,
            1.5 * dynamics::THETA_MAX,
            v,
            v,
            w,
        ],
    }
}
