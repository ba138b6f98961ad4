//! The maze's deployed policy, named once: every user of the shape (firmware, tools, tests,
//! the trainer's actor widths) refers to these.

use dcil_core::format;
use dcil_core::{ActionBounds, GoalSpace};
use dcil_runtime::SensorLimits;

use crate::dynamics;

/// State (x, y, θ).
pub const STATE: usize = 3;
/// Goal (x, y).
pub const GOAL: usize = 2;
/// The state's coordinates by name (CSV headers).
pub const STATE_NAMES: [&str; STATE] = ["x", "y", "theta"];
/// The state coordinate of the heading (radians): what a turn cut (`skills.eps_turn`) measures.
pub const HEADING: usize = 2;
/// The actor's hidden widths on the device (and so in training).
pub const HIDDEN: [usize; 2] = [64, 64];
/// The controller's tick period in microseconds (0.2 s): the time stamps of a closed-loop run.
pub const PERIOD_US: u64 = 200_000;
/// One steering action.
pub const ACTION: usize = 1;
/// Skill capacity of the device's table.
pub const SKILLS: usize = format::MAX_SKILLS;

dcil_runtime::device_policy!("maze");

/// p_G: the car's (x, y).
pub fn goal_space() -> GoalSpace<STATE, GOAL> {
    GoalSpace::prefix()
}

/// Steering in [−1, 1] rad/s ([`dynamics::MAX_STEER`] is 1).
pub const fn action_bounds() -> ActionBounds<ACTION> {
    ActionBounds::UNIT
}

/// The range a real car's state can take: inside the maze, |θ| within the dynamics' bound
/// with a margin for sensor noise.
pub const fn sensor_limits() -> SensorLimits<STATE> {
    SensorLimits {
        low: [0.0, 0.0, -7.0],
        high: [dynamics::SIZE, dynamics::SIZE, 7.0],
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_bounds_are_the_cars_steering_range() {
        let b = super::action_bounds();
        assert_eq!(b.low(), &[-super::dynamics::MAX_STEER]);
        assert_eq!(b.high(), &[super::dynamics::MAX_STEER]);
        let exact = dcil_core::ActionBounds::new([-1.0], [1.0]).unwrap();
        assert_eq!(b, exact);
    }
}
